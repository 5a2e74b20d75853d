//! The particle regions' own keys of a case (MD and DPD): `[region.particles]`, parsed from the
//! keys the case hands the region's solver and checked here (`SOLVER validate`,
//! docs/protocol.md §1). Errors name the file, the full key and the reason.

use proto::case::sizes::{machine_cores, machine_memory, MAX_POINTS};
use proto::case::Case;
use serde::{Deserialize, Serialize};

/// Bytes per particle: position, velocity, force and their copies (about 15 values of 8
/// bytes), tags and cell index, and its share of the half Verlet list (up to ~60 neighbours of
/// 4 bytes at the presets' densities); rounded up.
const BYTES_PER_PARTICLE: f64 = 512.0;

/// `[region.particles]`: the particle region's parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleParams {
    /// Fluid preset of the solver (its `PRESETS`).
    pub fluid: String,
    /// Box depth in z (periodic), region units.
    #[serde(default = "default_depth")]
    pub depth: f64,
    /// Random seed.
    #[serde(default)]
    pub seed: u64,
    /// Worker threads (0 = all cores).
    #[serde(default)]
    pub threads: usize,
    /// Width of the bins a coupled or wall face is split into (each bin has its own target
    /// velocity and adaptive force), region units.
    #[serde(default = "one")]
    pub bin_width: f64,
    /// Size (along x, along y) of the cells velocities are averaged over around each probe
    /// point (the full depth in z), region units.
    #[serde(default = "default_cell", deserialize_with = "pair")]
    pub sample_cell: [f64; 2],
    /// Apply the boundary pressure force (7) on walls and coupled faces.
    #[serde(default = "yes")]
    pub pressure_force: bool,
    /// Adaptive shear force (5) settings.
    #[serde(default)]
    pub shear: Option<ShearParams>,
    /// Velocity autocorrelation time τ_v of the fluid (for the statistical error of Eq. 2).
    #[serde(default)]
    pub autocorrelation_time: Option<f64>,
    /// Changes to the preset's parameters (σ follows from σ² = 2γk_BT).
    #[serde(default)]
    pub params: Option<FluidParams>,
}

/// Parameter changes on top of a fluid preset.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidParams {
    /// Dissipative coefficient γ (DPD and the MD thermostat).
    #[serde(default)]
    pub gamma: Option<f64>,
    /// Lennard-Jones ε (MD only).
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// Lennard-Jones σ_MD (MD only).
    #[serde(default)]
    pub sigma_lj: Option<f64>,
    /// Conservative coefficient a (DPD only).
    #[serde(default)]
    pub a: Option<f64>,
    /// Weight exponent k (DPD only).
    #[serde(default)]
    pub k: Option<f64>,
}

/// Adaptive shear force (Eq. 5) settings: C_{k+1} = C_k + α_k Δv_t every m steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearParams {
    /// Relaxation α (paper: 1).
    #[serde(default = "one")]
    pub alpha: f64,
    /// Steps averaged per update.
    #[serde(default = "default_m")]
    pub m: usize,
    /// Decaying gain α_k = max(α / (1 + k/k0), α_min) with k0 = this; absent: constant α.
    #[serde(default)]
    pub gain_decay: Option<f64>,
    /// Floor of the decaying gain.
    #[serde(default)]
    pub alpha_min: f64,
    /// Exponent p of the force weight w(h) = (1 - h/r_c)^p (paper: 4).
    #[serde(default = "default_weight_power")]
    pub weight_power: i32,
}

/// Exactly two numbers: a list of any other length is an error, not truncated or padded.
fn pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v: Vec<f64> = Vec::deserialize(d)?;
    <[f64; 2]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(v.len(), &"exactly two numbers, [a, b]"))
}
fn one() -> f64 {
    1.0
}
fn default_m() -> usize {
    100
}
fn default_weight_power() -> i32 {
    4
}
fn yes() -> bool {
    true
}
fn default_cell() -> [f64; 2] {
    [1.0, 1.0]
}
fn default_depth() -> f64 {
    10.0
}

fn positive(case: &Case, key: &str, v: f64) -> proto::Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(case.invalid(key, format!("must be a finite number > 0, got {v}")))
    }
}

/// Region `index`'s `[region.particles]`, parsed and checked: every key of the section
/// known, every number in range, and the region within the machine's bins and cores (its
/// memory, which needs the fluid's density: [`check_memory`]).
pub fn particle_params(case: &Case, index: usize) -> proto::Result<ParticleParams> {
    let r = &case.regions[index];
    let key = |k: &str| format!("region[{index}] ({}).{k}", r.name);
    if r.exclude().is_some() {
        return Err(case.invalid(
            key("exclude"),
            "a particle region cannot exclude a rectangle (only ns regions take one): split \
             the region into rectangles instead",
        ));
    }
    for k in r.solver_keys.keys() {
        match k.as_str() {
            "particles" => {}
            "ns" => return Err(case.invalid(key("ns"), "only ns regions take [region.ns]")),
            other => {
                return Err(case.invalid(
                    key(other),
                    format!(
                        "unknown field `{other}`: a particle region takes [region.particles] \
                         besides the keys of every region"
                    ),
                ))
            }
        }
    }
    let Some(section) = r.solver_keys.get("particles") else {
        return Err(case.invalid(
            key("particles"),
            "a particle region needs [region.particles] with at least `fluid`",
        ));
    };
    // the nested tables first, so that their errors name them
    if let Some(t) = section.get("params") {
        case.parse_key::<FluidParams>(key("particles.params"), t)?;
    }
    if let Some(t) = section.get("shear") {
        case.parse_key::<ShearParams>(key("particles.shear"), t)?;
    }
    let p: ParticleParams = case.parse_key(key("particles"), section)?;
    positive(case, &key("particles.depth"), p.depth)?;
    positive(case, &key("particles.bin_width"), p.bin_width)?;
    positive(case, &key("particles.sample_cell[0]"), p.sample_cell[0])?;
    positive(case, &key("particles.sample_cell[1]"), p.sample_cell[1])?;
    if let Some(fp) = &p.params {
        for (name, v) in [
            ("gamma", fp.gamma),
            ("epsilon", fp.epsilon),
            ("sigma_lj", fp.sigma_lj),
            ("a", fp.a),
            ("k", fp.k),
        ] {
            if let Some(v) = v {
                positive(case, &key(&format!("particles.params.{name}")), v)?;
            }
        }
    }
    if let Some(t) = p.autocorrelation_time {
        positive(case, &key("particles.autocorrelation_time"), t)?;
    }
    if let Some(sh) = &p.shear {
        positive(case, &key("particles.shear.alpha"), sh.alpha)?;
        if sh.m == 0 {
            return Err(case.invalid(key("particles.shear.m"), "must be at least 1"));
        }
        if let Some(k0) = sh.gain_decay {
            positive(case, &key("particles.shear.gain_decay"), k0)?;
        }
        if !(1..=8).contains(&sh.weight_power) {
            return Err(case.invalid(
                key("particles.shear.weight_power"),
                "must be an integer from 1 to 8 (paper: 4)",
            ));
        }
    }
    // what the machine can hold: bins per face, threads, memory
    let l = proto::units::UnitMap::between(case.units, r.units_or(case.units)).length;
    let longest = (r.x[1] - r.x[0]).max(r.y[1] - r.y[0]) * l;
    let bins = longest / p.bin_width;
    if bins.is_nan() || bins > MAX_POINTS as f64 {
        return Err(case.invalid(
            key("particles.bin_width"),
            format!(
                "{} makes {bins:.3e} bins along a side of length {longest}: at most {MAX_POINTS}",
                p.bin_width
            ),
        ));
    }
    let cores = machine_cores();
    if p.threads > cores {
        return Err(case.invalid(
            key("particles.threads"),
            format!(
                "{} threads on a machine with {cores} cores: use at most {cores} (0 = all)",
                p.threads
            ),
        ));
    }
    Ok(p)
}

/// The region's estimated memory at number `density` within the machine's: the bytes, or the
/// error naming `particles.depth`.
pub fn check_memory(
    case: &Case,
    index: usize,
    p: &ParticleParams,
    density: f64,
) -> proto::Result<f64> {
    let (bytes, what) = memory(case, index, p, density);
    if let Some(mem) = machine_memory() {
        if bytes.is_nan() || bytes > mem {
            let r = &case.regions[index];
            return Err(case.invalid(
                format!("region[{index}] ({}).particles.depth", r.name),
                format!(
                    "{what} need about {} of memory, more than this machine's {}: make the region smaller",
                    proto::case::sizes::gib(bytes),
                    proto::case::sizes::gib(mem)
                ),
            ));
        }
    }
    Ok(bytes)
}

/// Estimated memory of the region's process at number `density`, bytes, and what it counts.
pub fn memory(case: &Case, index: usize, p: &ParticleParams, density: f64) -> (f64, String) {
    let r = &case.regions[index];
    let l = proto::units::UnitMap::between(case.units, r.units_or(case.units)).length;
    let volume = (r.x[1] - r.x[0]) * l * (r.y[1] - r.y[0]) * l * p.depth;
    let n = density * volume;
    (
        n * BYTES_PER_PARTICLE,
        format!("about {n:.3e} particles (volume {volume:.3e} at density {density})"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn couette() -> (String, std::path::PathBuf) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/dpd-ns-couette-small.toml");
        (std::fs::read_to_string(&path).expect("case file"), path)
    }

    /// The particle region of `text` and its verdict.
    fn verdict(text: &str, path: &Path) -> proto::Result<ParticleParams> {
        let case = Case::from_toml(text, path).expect("the generic keys load");
        let i = case.region_index("dpd").expect("a dpd region");
        particle_params(&case, i)
    }

    /// `particles.shear.weight_power` from 1 to 8: 3 is read, 0 and 9 are refused with the key.
    #[test]
    fn shear_weight_power_is_range_checked() {
        let (text, path) = couette();
        let good = text.replace("shear = { ", "shear = { weight_power = 3, ");
        assert_ne!(good, text, "the case has an adaptive-shear table");
        let p = verdict(&good, &path).expect("weight_power = 3 is valid");
        assert_eq!(p.shear.as_ref().map(|s| s.weight_power), Some(3));
        for bad in ["0", "9"] {
            let t = text.replace("shear = { ", &format!("shear = {{ weight_power = {bad}, "));
            match verdict(&t, &path) {
                Err(proto::ProtoError::CaseInvalid { key, reason, .. }) => {
                    assert!(key.ends_with("particles.shear.weight_power"), "{key}");
                    assert!(reason.contains("1 to 8"), "{reason}");
                }
                other => panic!("weight_power = {bad} accepted: {other:?}"),
            }
        }
    }

    /// An unknown key of the section and one of its sub-tables are refused naming the table.
    #[test]
    fn unknown_keys_name_their_table() {
        let (text, path) = couette();
        for (from, to, key, says) in [
            (
                "shear = { ",
                "shear = { beta = 1, ",
                "particles.shear",
                "unknown field `beta`",
            ),
            (
                "[region.particles]\n",
                "[region.particles]\ncolour = 1\n",
                "particles",
                "unknown field `colour`",
            ),
        ] {
            let t = text.replace(from, to);
            assert_ne!(t, text, "{from}");
            match verdict(&t, &path) {
                Err(proto::ProtoError::CaseInvalid { key: k, reason, .. }) => {
                    assert!(k.ends_with(key), "{k}");
                    assert!(reason.contains(says), "{reason}");
                }
                other => panic!("{to} accepted: {other:?}"),
            }
        }
    }
}
