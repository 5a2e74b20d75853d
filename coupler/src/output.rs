//! The run folder (ARCHITECTURE.md §6): `summary.json`, one `<cut>.csv` and `<cut>.png` per cut,
//! `residuals.csv`, and the solvers' own files (VTK fields, logs).

use crate::error::{CouplerError, Result};
use crate::reference::CutStations;
use crate::statistics::AveragedError;
use proto::case::{Case, Cut, FieldMap, Region, Singular};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a region did.
#[derive(Debug, Clone, Serialize)]
pub struct RegionReport {
    /// Model: the case's `solver`, then what the binary announced in the handshake.
    pub solver: String,
    /// Executable that ran (absolute path).
    pub binary: String,
    /// Solver's own description (sent with `ready`).
    pub describe: String,
    /// Compute wall time (not waiting), seconds.
    pub wall_s: f64,
    #[serde(skip)]
    pub(crate) compute_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Copies of the region run (`replicas`); steps and wall time are each copy's.
    pub replicas: u32,
    /// Particles, all replicas together (0 for a continuum).
    pub particles: u64,
    /// particles × steps / wall_s (0 for a continuum).
    pub particle_steps_per_s: f64,
    /// Cells × steps / wall_s (continuum only).
    pub cell_steps_per_s: f64,
    /// Last compatibility correction of Dirichlet data (velocity units).
    pub flux_correction: f64,
    /// A particle region's open-boundary balance as it wrote it in `<region>-faces.json`:
    /// insertions, deletions, failed insertions, the particle count at the start and end, the
    /// pending flux balance, the mass-flux corrections and the insertion (USHER) counters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub open_boundaries: Option<serde_json::Value>,
    /// A particle region's wall seconds per stage of its step (drift, insertion, neighbours,
    /// pair_forces, finish, models, sampling), from its `<region>-faces.json`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stages: Option<serde_json::Value>,
    #[serde(skip)]
    cells: u64,
}

impl RegionReport {
    /// Empty report for a region whose solver advances `cells` grid cells per step (0: none).
    pub fn new(r: &Region, binary: &Path, cells: u64) -> Self {
        RegionReport {
            solver: r.solver.as_str().into(),
            binary: binary
                .canonicalize()
                .unwrap_or_else(|_| binary.to_path_buf())
                .display()
                .to_string(),
            describe: String::new(),
            wall_s: 0.0,
            compute_s: 0.0,
            steps: 0,
            replicas: r.replicas.max(1),
            particles: 0,
            particle_steps_per_s: 0.0,
            cell_steps_per_s: 0.0,
            flux_correction: 0.0,
            open_boundaries: None,
            stages: None,
            cells,
        }
    }
    fn finish(&mut self) {
        self.wall_s = self.compute_s;
        if self.compute_s > 0.0 {
            self.particle_steps_per_s = self.particles as f64 * self.steps as f64 / self.compute_s;
            self.cell_steps_per_s = self.cells as f64 * self.steps as f64 / self.compute_s;
        }
    }
}

/// One phase.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct PhaseReport {
    /// Name.
    pub name: String,
    /// Iterations run.
    pub iterations: u64,
    /// Whether its end condition was met.
    pub steady: bool,
    /// Last residual (max boundary-value change / U).
    pub final_residual: f64,
}

/// Errors of one cut against its reference.
#[derive(Debug, Clone, Serialize)]
pub struct CutErrors {
    /// `exact`, the reference file, or the reference case.
    pub reference: String,
    /// RMS of the compared differences / U.
    pub l2_rel: f64,
    /// Largest difference (velocity units).
    pub linf: f64,
    /// linf / U.
    pub linf_rel: f64,
    /// Values compared.
    pub compared: usize,
    /// Largest expected standard error (Eqs. 1–2) of a particle-sampled point / U.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_rel: Option<f64>,
    /// Coupling-driven noise of the averaged profile within the averaging phase / U: the part
    /// of the batch-means standard error of the particle-sampled points that the
    /// window-to-window scatter does not explain, √(max(0, ⟨se_batch²⟩ − ⟨se_window²⟩)) over the
    /// points (noise correlated over a few windows, e.g. of an interface-stress control; not in
    /// `noise_rel`). The slow Schwarz mode that the averaging keeps from the transient is
    /// `slow_mode_rel`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling_noise_rel: Option<f64>,
    /// RMS over the particle-sampled points of the batch-means standard error of the averaged
    /// value (sampling and coupling noise together) / U.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile_se_rel: Option<f64>,
    /// Largest standard deviation, over the particle-sampled boundaries, of the slowly wandering
    /// part of the exchanged values in the windows before the averaging phase / U: the slow
    /// Schwarz mode, σ_s (`slow_mode::slow_mode_sd`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slow_mode_rel: Option<f64>,
    /// Relaxation time τ_s of the slow Schwarz mode (case time units), fitted to the start-up
    /// of the same boundary's history (`slow_mode::relaxation_windows` × the exchange
    /// interval of the phase before averaging). For a channel ≈ H²/(π²ν).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slow_mode_time: Option<f64>,
    /// What the averaged profile keeps of the slow mode / U: σ_s · √(2x(1 − x(1 − e^(−1/x)))),
    /// x = τ_s / T_avg, when the averaging phase sends each window's values
    /// (`boundary_values = "window"`); σ_s with running averages (the mode stays in its state
    /// at the start of averaging) or when τ_s is unknown.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slow_mode_se_rel: Option<f64>,
    /// Standard error of the averaged profile at its worst particle-sampled point / U, all
    /// sources together: √(noise_rel² + max(coupling_noise_rel, slow_mode_se_rel)²) (the two
    /// correlated parts are estimates of overlapping things, so the larger of them counts).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total_se_rel: Option<f64>,
    /// Windows of the averaging phase behind `profile_se_rel` and `density_se_rel`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub averaged_windows: Option<usize>,
    /// Largest deviation of the particle number density from its mean along the cut, relative.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_dev: Option<f64>,
    /// Largest standard error of a point's density relative to the mean along the cut, from
    /// the window-to-window scatter of the cell density over the averaging phase.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density_se_rel: Option<f64>,
    /// The points near the cut's singular point, compared apart (not in `linf`, `l2_rel`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub singular: Option<SingularErrors>,
    /// Largest |∇·v| along the cut (1 / time units) and where (arclength), with
    /// `divergence_h`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_max: Option<(f64, f64)>,
}

/// Errors of the points within `radius` of a singular point.
#[derive(Debug, Clone, Serialize)]
pub struct SingularErrors {
    /// The point (case coordinates).
    pub at: [f64; 2],
    /// Radius (case units).
    pub radius: f64,
    /// Values compared there.
    pub compared: usize,
    /// The stations compared there (case coordinates).
    pub stations: Vec<[f64; 2]>,
    /// Largest difference there (velocity units).
    pub linf: f64,
    /// linf / U.
    pub linf_rel: f64,
}

impl CutErrors {
    /// Enter the slow Schwarz mode of the run, (sd, relaxation time, what the average keeps),
    /// case units, relative to `u_scale`, and the total standard error it gives with the
    /// sampling and coupling noise (see the fields).
    pub fn set_slow_mode(&mut self, slow: Option<(f64, Option<f64>, f64)>, u_scale: f64) {
        self.slow_mode_rel = slow.map(|s| s.0 / u_scale);
        self.slow_mode_time = slow.and_then(|s| s.1);
        self.slow_mode_se_rel = slow.map(|s| s.2 / u_scale);
        let correlated = self
            .coupling_noise_rel
            .into_iter()
            .chain(self.slow_mode_se_rel)
            .fold(0.0, f64::max);
        self.total_se_rel = self.noise_rel.map(|n| n.hypot(correlated));
    }
}

/// Result along one cut.
#[derive(Debug, Clone)]
pub struct CutResult {
    /// Cut name.
    pub name: String,
    /// Stations.
    pub st: CutStations,
    /// u.
    pub u: Vec<f64>,
    /// v.
    pub v: Vec<f64>,
    /// Particle number density where sampled from particles.
    pub density: Vec<Option<f64>>,
    /// Expected standard error of particle-sampled values (case units).
    pub se: Vec<Option<f64>>,
    /// Standard errors from the window series of the averaging phase (case units).
    pub averaged: Vec<Option<AveragedError>>,
    /// Region the value came from.
    pub region: Vec<usize>,
    /// The cell each particle-sampled value is the average over, `[lo, hi]` (case
    /// coordinates; None for a continuum region's value, taken at the station itself).
    pub cell: Vec<Option<[[f64; 2]; 2]>>,
    /// ∇·v at each station (1 / time units), with `divergence_h`; None where a neighbour lies
    /// outside every region.
    pub divergence: Option<Vec<Option<f64>>>,
    /// The cut's singular point.
    pub singular: Option<Singular>,
    /// Errors (None without reference).
    pub errors: Option<CutErrors>,
}

/// ∇·v at each station from its four neighbours' [u, v] (in the order of
/// `plan::StencilPlan`: x + h, x − h, y + h, y − h): (u₊ − u₋ + v₊ − v₋) / 2h.
pub fn divergence(neighbours: &[Option<[f64; 2]>], h: f64) -> Vec<Option<f64>> {
    neighbours
        .chunks(4)
        .map(|c| match c {
            [Some(xp), Some(xm), Some(yp), Some(ym)] => {
                Some((xp[0] - xm[0] + yp[1] - ym[1]) / (2.0 * h))
            }
            _ => None,
        })
        .collect()
}

/// The sampled fields of one `[[map]]`, case units.
#[derive(Debug, Clone)]
pub struct MapResult {
    /// Map name.
    pub name: String,
    /// Cells along x and y.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// x and y extents.
    pub extent: [[f64; 2]; 2],
    /// Cell centres, row by row from the lowest y.
    pub points: Vec<[f64; 2]>,
    /// u (None outside every region).
    pub u: Vec<Option<f64>>,
    /// v.
    pub v: Vec<Option<f64>>,
    /// Number density where sampled from particles.
    pub density: Vec<Option<f64>>,
    /// Region the value came from.
    pub region: Vec<Option<usize>>,
}

impl MapResult {
    /// Empty result on the map's cell centres.
    pub fn new(m: &FieldMap, points: &[[f64; 2]]) -> Self {
        let n = points.len();
        MapResult {
            name: m.name.clone(),
            nx: m.nx,
            ny: m.ny,
            extent: [m.x, m.y],
            points: points.to_vec(),
            u: vec![None; n],
            v: vec![None; n],
            density: vec![None; n],
            region: vec![None; n],
        }
    }

    /// Each sampling region's median density over the map, and every cell's density relative
    /// to its own region's median ([`crate::density`]).
    pub fn relative_density(&self) -> (Vec<(usize, f64)>, Vec<Option<f64>>) {
        crate::density::relative(&self.density, &self.region, crate::density::Bulk::Median)
    }

    /// `summary.json` entry: the density extremes relative to the bulk of the region that
    /// sampled them, where, and each region's bulk (median, case units).
    pub fn summary(&self, region_names: &[String]) -> MapSummary {
        let (bulks, rel) = self.relative_density();
        if bulks.is_empty() {
            return MapSummary::Points {
                points: self.points.len(),
            };
        }
        let ext = |better: fn(f64, f64) -> bool| {
            let mut best: Option<(f64, [f64; 2])> = None;
            for (d, p) in rel.iter().zip(&self.points) {
                if let Some(d) = d {
                    if best.is_none_or(|b| better(*d, b.0)) {
                        best = Some((*d, *p));
                    }
                }
            }
            best
        };
        let max = ext(|a, b| a > b);
        let min = ext(|a, b| a < b);
        let density_median = bulks
            .iter()
            .map(|(r, b)| {
                let name = region_names
                    .get(*r)
                    .cloned()
                    .unwrap_or_else(|| r.to_string());
                (name, *b)
            })
            .collect();
        MapSummary::Density {
            points: self.points.len(),
            density_median,
            density_max_rel: max.map(|m| m.0),
            density_max_at: max.map(|m| m.1),
            density_min_rel: min.map(|m| m.0),
            density_min_at: min.map(|m| m.1),
        }
    }
}

/// `summary.json` → `maps` → one field map.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum MapSummary {
    /// No region sampled a density.
    Points {
        /// Points of the map.
        points: usize,
    },
    /// The density extremes relative to the bulk of the region that sampled them.
    Density {
        /// Points of the map.
        points: usize,
        /// Each sampling region's median density, case units.
        density_median: BTreeMap<String, f64>,
        /// Largest density relative to its region's median.
        density_max_rel: Option<f64>,
        /// Where.
        density_max_at: Option<[f64; 2]>,
        /// Smallest density relative to its region's median.
        density_min_rel: Option<f64>,
        /// Where.
        density_min_at: Option<[f64; 2]>,
    },
}

impl CutResult {
    /// Each sampling region's mean density along the cut, and every point's density relative
    /// to its own region's mean ([`crate::density`]).
    pub fn relative_density(&self) -> (Vec<(usize, f64)>, Vec<Option<f64>>) {
        let region: Vec<Option<usize>> = self.region.iter().map(|r| Some(*r)).collect();
        crate::density::relative(&self.density, &region, crate::density::Bulk::Mean)
    }

    /// Empty result on the cut's stations.
    pub fn new(cut: &Cut, st: &CutStations) -> Self {
        let n = st.points.len();
        CutResult {
            name: cut.name.clone(),
            st: st.clone(),
            u: vec![0.0; n],
            v: vec![0.0; n],
            density: vec![None; n],
            se: vec![None; n],
            averaged: vec![None; n],
            region: vec![0; n],
            cell: vec![None; n],
            divergence: None,
            singular: cut.singular,
            errors: None,
        }
    }

    /// Whether the value at station `k` was taken within the singular point's radius: the
    /// nearest point of the cell it was sampled over (of the station itself, for a continuum
    /// value) is within `radius` of `at`.
    fn near_singular(&self, k: usize) -> bool {
        self.singular.is_some_and(|sg| {
            let p = self.st.points[k];
            let [lo, hi] = self.cell[k].unwrap_or([p, p]);
            let d = |c: usize| (lo[c] - sg.at[c]).max(sg.at[c] - hi[c]).max(0.0);
            d(0).hypot(d(1)) <= sg.radius
        })
    }

    /// Compare with the reference where it is known and not excluded.
    pub fn compute_errors(&mut self, u_scale: f64) {
        let mut sum2 = 0.0;
        let mut n = 0usize;
        let mut linf: f64 = 0.0;
        let (mut n_sing, mut linf_sing) = (0usize, 0.0f64);
        let mut stations = Vec::new();
        for k in 0..self.u.len() {
            if self.st.excluded[k] {
                continue;
            }
            let near = self.near_singular(k);
            if near && self.st.reference[k].iter().any(Option::is_some) {
                stations.push(self.st.points[k]);
            }
            for (c, val) in [(0, self.u[k]), (1, self.v[k])] {
                if let Some(r) = self.st.reference[k][c] {
                    let d = val - r;
                    if near {
                        n_sing += 1;
                        linf_sing = linf_sing.max(d.abs());
                        continue;
                    }
                    sum2 += d * d;
                    n += 1;
                    linf = linf.max(d.abs());
                }
            }
        }
        let singular = self.singular.map(|sg| SingularErrors {
            at: sg.at,
            radius: sg.radius,
            compared: n_sing,
            stations,
            linf: linf_sing,
            linf_rel: linf_sing / u_scale,
        });
        let divergence_max = self.divergence.as_ref().and_then(|d| {
            d.iter()
                .zip(&self.st.s)
                .filter_map(|(v, s)| v.map(|v| (v.abs(), *s)))
                .reduce(|a, b| if b.0 > a.0 { b } else { a })
        });
        let noise = self
            .se
            .iter()
            .flatten()
            .cloned()
            .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.max(b))));
        let (_, rel) = self.relative_density();
        let density_dev = rel
            .iter()
            .flatten()
            .map(|d| (d - 1.0).abs())
            .reduce(f64::max);
        let density_se_rel = density_dev.and_then(|_| {
            rel.iter()
                .zip(&self.density)
                .zip(&self.averaged)
                .filter_map(|((r, d), a)| Some(a.as_ref()?.density? * (*r)? / (*d)?))
                .reduce(f64::max)
        });
        let pairs: Vec<(f64, f64)> = self
            .averaged
            .iter()
            .flatten()
            .filter_map(|a| Some((a.window?, a.batch?)))
            .collect();
        let (coupling_noise_rel, profile_se_rel) = if pairs.is_empty() {
            (None, None)
        } else {
            let m = pairs.len() as f64;
            let w2 = pairs.iter().map(|p| p.0 * p.0).sum::<f64>() / m;
            let b2 = pairs.iter().map(|p| p.1 * p.1).sum::<f64>() / m;
            (
                Some((b2 - w2).max(0.0).sqrt() / u_scale),
                Some(b2.sqrt() / u_scale),
            )
        };
        let averaged_windows = self.averaged.iter().flatten().map(|a| a.windows).max();
        if n > 0 {
            self.errors = Some(CutErrors {
                coupling_noise_rel,
                profile_se_rel,
                slow_mode_rel: None,
                slow_mode_time: None,
                slow_mode_se_rel: None,
                total_se_rel: None,
                averaged_windows,
                density_se_rel,
                reference: self.st.label.clone(),
                l2_rel: (sum2 / n as f64).sqrt() / u_scale,
                linf,
                linf_rel: linf / u_scale,
                compared: n,
                noise_rel: noise.map(|x| x / u_scale),
                density_dev,
                singular,
                divergence_max,
            });
        }
    }
}

/// How a run ended (`summary.json` → `status`, written as its string).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunStatus {
    /// Every phase that tests steadiness reached it.
    Converged,
    /// A phase ended at its `max_iterations` before it was steady or settled.
    MaxIterations,
    /// Outside the `[health]` bounds (a verdict `fail`): never converged.
    Unhealthy,
    /// A zero-overlap interface's velocity jump still scatters from window to window beyond
    /// what a settled interface loop gives (`interfaces` → `settling`): never converged.
    InterfaceUnsettled,
    /// Stopped by SIGINT/SIGTERM.
    Interrupted,
    /// Stopped by an error (`summary.json` → `error`).
    Failed,
}

impl RunStatus {
    /// Every status, for parsing.
    pub const ALL: [RunStatus; 6] = [
        RunStatus::Converged,
        RunStatus::MaxIterations,
        RunStatus::Unhealthy,
        RunStatus::InterfaceUnsettled,
        RunStatus::Interrupted,
        RunStatus::Failed,
    ];

    /// The string of `summary.json`.
    pub fn as_str(&self) -> &'static str {
        match self {
            RunStatus::Converged => "converged",
            RunStatus::MaxIterations => "max_iterations",
            RunStatus::Unhealthy => "unhealthy",
            RunStatus::InterfaceUnsettled => "interface_unsettled",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        }
    }
}

impl std::fmt::Display for RunStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialEq<&str> for RunStatus {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl std::str::FromStr for RunStatus {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        RunStatus::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown run status `{s}`; expected one of {}",
                    RunStatus::ALL.map(|k| k.as_str()).join(", ")
                )
            })
    }
}

impl serde::Serialize for RunStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> serde::Deserialize<'de> for RunStatus {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Everything `summary.json` says.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Case name.
    pub case: String,
    /// How the run ended.
    pub status: RunStatus,
    /// Failure reason.
    pub error: Option<String>,
    /// When the failure was detected (unix seconds).
    pub failed_at_unix: Option<f64>,
    /// Run id (channel scope).
    pub run_id: String,
    /// Schwarz iterations in all phases.
    pub iterations: u64,
    /// Total wall time, seconds.
    pub wall_s: f64,
    /// Wall time of the coupled iterations.
    pub coupled_s: f64,
    /// Time of the iterations not spent computing on the critical path (messages, mapping,
    /// wake-ups), seconds.
    pub exchange_s: f64,
    /// Per region.
    pub regions: Vec<RegionReport>,
    /// Per phase.
    pub phases: Vec<PhaseReport>,
    /// Wall time of each phase's exchanges in this process, seconds (a resumed phase counts
    /// from the resume).
    pub phase_wall_s: BTreeMap<String, f64>,
    /// Cuts.
    pub cuts: Vec<CutResult>,
    /// Field maps.
    pub maps: Vec<MapResult>,
    /// (iteration, phase, residual, noise).
    pub residuals: Vec<(u64, usize, f64, f64)>,
    /// Per particle-sourced boundary: expected and measured statistical error.
    pub statistical_error: BTreeMap<String, crate::tracker::BoundaryError>,
    /// Per zero-overlap interface: stress and velocity jump.
    pub interfaces: BTreeMap<String, crate::interface::InterfaceReport>,
    /// The warm start the run began from (`schedule.warm_start`).
    pub warm_start: Option<WarmStartReport>,
    /// Per particle region: its health in each phase (docs/health.md).
    pub health: BTreeMap<String, Vec<crate::health::PhaseHealth>>,
    /// Per particle region: its isothermal Mach number.
    pub compressibility: Vec<crate::compressibility::Compressibility>,
    /// Wall time per stage of the coupler in this process.
    pub timers: crate::pipeline::timers::TimersReport,
    region_names: Vec<String>,
}

/// What the warm start did (`summary.json` → `warm_start`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct WarmStartReport {
    /// Its run folder.
    pub folder: std::path::PathBuf,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Viscosity, case units.
    pub nu: f64,
    /// Time step, case units.
    pub dt: f64,
    /// Window between steady-state tests, case units.
    pub tau: f64,
    /// Windows run.
    pub iterations: u64,
    /// `converged` or `max_iterations`.
    pub status: RunStatus,
    /// Wall time, seconds.
    pub wall_s: f64,
}

impl RunReport {
    /// A report with nothing run yet.
    pub fn empty(case: &Case) -> Self {
        RunReport {
            case: case.name.clone(),
            status: RunStatus::Failed,
            error: None,
            failed_at_unix: None,
            run_id: String::new(),
            iterations: 0,
            wall_s: 0.0,
            coupled_s: 0.0,
            exchange_s: 0.0,
            regions: Vec::new(),
            phases: Vec::new(),
            phase_wall_s: BTreeMap::new(),
            cuts: Vec::new(),
            maps: Vec::new(),
            residuals: Vec::new(),
            statistical_error: BTreeMap::new(),
            interfaces: BTreeMap::new(),
            warm_start: None,
            health: BTreeMap::new(),
            compressibility: Vec::new(),
            timers: Default::default(),
            region_names: case.regions.iter().map(|r| r.name.clone()).collect(),
        }
    }

    /// The JSON document.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self.summary()).unwrap_or(serde_json::Value::Null)
    }

    /// The typed `summary.json`.
    pub fn summary(&self) -> Summary<'_> {
        let regions = self
            .region_names
            .iter()
            .zip(&self.regions)
            .map(|(n, r)| {
                let mut r = r.clone();
                r.finish();
                (n.clone(), r)
            })
            .collect();
        Summary {
            case: &self.case,
            status: &self.status,
            error: self.error.as_deref(),
            failed_at_unix: self.failed_at_unix,
            run_id: &self.run_id,
            iterations: self.iterations,
            wall_s: self.wall_s,
            coupled_s: self.coupled_s,
            exchange_s: self.exchange_s,
            exchange_fraction: if self.coupled_s > 0.0 {
                self.exchange_s / self.coupled_s
            } else {
                0.0
            },
            phases: &self.phases,
            phase_wall_s: &self.phase_wall_s,
            regions,
            errors: self
                .cuts
                .iter()
                .filter_map(|c| c.errors.as_ref().map(|e| (c.name.clone(), e)))
                .collect(),
            maps: self
                .maps
                .iter()
                .map(|m| (m.name.clone(), m.summary(&self.region_names)))
                .collect(),
            statistical_error: &self.statistical_error,
            interfaces: &self.interfaces,
            warm_start: self.warm_start.as_ref(),
            health: &self.health,
            compressibility: self
                .compressibility
                .iter()
                .map(|c| (c.region.clone(), c))
                .collect(),
            timers: self.timers,
        }
    }
}

/// `summary.json` (README lists every key; serialised through `serde_json::Value`, so the keys
/// come out sorted).
#[derive(Debug, serde::Serialize)]
pub struct Summary<'r> {
    /// Case name.
    pub case: &'r str,
    /// [`RunReport::status`].
    pub status: &'r RunStatus,
    /// Failure reason.
    pub error: Option<&'r str>,
    /// When the failure was detected (unix seconds).
    pub failed_at_unix: Option<f64>,
    /// Run id.
    pub run_id: &'r str,
    /// Schwarz iterations in all phases.
    pub iterations: u64,
    /// Total wall time, seconds.
    pub wall_s: f64,
    /// Wall time of the coupled iterations, seconds.
    pub coupled_s: f64,
    /// Exchange overhead, seconds.
    pub exchange_s: f64,
    /// `exchange_s` / `coupled_s`.
    pub exchange_fraction: f64,
    /// Per phase.
    pub phases: &'r [PhaseReport],
    /// Wall time per phase, seconds.
    pub phase_wall_s: &'r BTreeMap<String, f64>,
    /// Per region, by name.
    pub regions: BTreeMap<String, RegionReport>,
    /// Per cut with a reference, by name.
    pub errors: BTreeMap<String, &'r CutErrors>,
    /// Per field map, by name.
    pub maps: BTreeMap<String, MapSummary>,
    /// Per particle-sourced boundary.
    pub statistical_error: &'r BTreeMap<String, crate::tracker::BoundaryError>,
    /// Per zero-overlap interface.
    pub interfaces: &'r BTreeMap<String, crate::interface::InterfaceReport>,
    /// The warm start.
    pub warm_start: Option<&'r WarmStartReport>,
    /// Per particle region: its health in each phase.
    pub health: &'r BTreeMap<String, Vec<crate::health::PhaseHealth>>,
    /// Per particle region: c_T and Ma_T = v̄ / c_T ([`crate::compressibility`]).
    pub compressibility: BTreeMap<String, &'r crate::compressibility::Compressibility>,
    /// Wall time per stage of the coupler.
    pub timers: crate::pipeline::timers::TimersReport,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> CouplerError + '_ {
    move |e| CouplerError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Write `summary.json`.
pub fn write_summary(out: &Path, report: &RunReport) -> Result<PathBuf> {
    let p = out.join("summary.json");
    let text = serde_json::to_string_pretty(&report.to_json()).unwrap_or_else(|_| "{}".into());
    std::fs::write(&p, text + "\n").map_err(io_err(&p))?;
    Ok(p)
}

/// Copy each particle region's open-boundary balance from the `<region>-faces.json` it wrote
/// at the end of the run into its report (replica 0's, for a replicated region) (a region without that file, e.g. a continuum or a
/// third-party solver, has none).
pub fn attach_open_boundaries(out: &Path, report: &mut RunReport) {
    for (name, r) in report.region_names.iter().zip(report.regions.iter_mut()) {
        let p = out.join(format!("{name}-faces.json"));
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        match serde_json::from_str::<serde_json::Value>(&text) {
            Ok(v) => {
                r.open_boundaries = v.get("open_boundaries").cloned();
                r.stages = v.get("stages").cloned();
            }
            Err(e) => eprintln!(
                "warning: {} is not JSON ({e}); its balance is not in the summary",
                p.display()
            ),
        }
    }
}

/// Write `residuals.csv`: iteration, phase, residual and noise (relative to the velocity
/// scale) of every exchange.
pub fn write_residuals(case: &Case, out: &Path, report: &RunReport) -> Result<()> {
    let p = out.join("residuals.csv");
    let mut f = std::fs::File::create(&p).map_err(io_err(&p))?;
    writeln!(f, "iteration,phase,residual,noise").map_err(io_err(&p))?;
    for (it, ph, r, n) in &report.residuals {
        writeln!(f, "{it},{},{r:e},{n:e}", case.phases[*ph].name).map_err(io_err(&p))?;
    }
    Ok(())
}

/// `<cut>.csv`: s,x,y,u,v[,density,density_se][,se,se_window,se_batch][,u_ref,v_ref].
pub fn write_cut_csv(out: &Path, c: &CutResult) -> Result<()> {
    let p = out.join(format!("{}.csv", c.name));
    let mut f = std::fs::File::create(&p).map_err(io_err(&p))?;
    let has_density = c.density.iter().any(Option::is_some);
    let has_se = c.se.iter().any(Option::is_some);
    let has_ref =
        c.st.reference
            .iter()
            .any(|r| r[0].is_some() || r[1].is_some());
    let mut header = String::from("s,x,y,u,v");
    if has_density {
        header += ",density,density_se";
    }
    if has_se {
        header += ",se,se_window,se_batch";
    }
    if has_ref {
        header += ",u_ref,v_ref";
    }
    if c.divergence.is_some() {
        header += ",divergence";
    }
    writeln!(f, "{header}").map_err(io_err(&p))?;
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.9e}")).unwrap_or_default();
    for k in 0..c.u.len() {
        let p0 = c.st.points[k];
        let mut line = format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            c.st.s[k], p0[0], p0[1], c.u[k], c.v[k]
        );
        if has_density {
            let a = c.averaged[k];
            line += &format!(",{},{}", opt(c.density[k]), opt(a.and_then(|a| a.density)));
        }
        if has_se {
            let a = c.averaged[k];
            line += &format!(
                ",{},{},{}",
                opt(c.se[k]),
                opt(a.and_then(|a| a.window)),
                opt(a.and_then(|a| a.batch))
            );
        }
        if has_ref {
            line += &format!(
                ",{},{}",
                opt(c.st.reference[k][0]),
                opt(c.st.reference[k][1])
            );
        }
        if let Some(d) = &c.divergence {
            line += &format!(",{}", opt(d[k]));
        }
        writeln!(f, "{line}").map_err(io_err(&p))?;
    }
    Ok(())
}

/// `<map>.csv`: x,y,u,v,density,region (empty where a cell centre lies in no region or has
/// no particles).
pub fn write_map_csv(out: &Path, m: &MapResult) -> Result<()> {
    let p = out.join(format!("{}.csv", m.name));
    let mut f = std::fs::File::create(&p).map_err(io_err(&p))?;
    writeln!(f, "x,y,u,v,density,region").map_err(io_err(&p))?;
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.9e}")).unwrap_or_default();
    for k in 0..m.points.len() {
        writeln!(
            f,
            "{:.9e},{:.9e},{},{},{},{}",
            m.points[k][0],
            m.points[k][1],
            opt(m.u[k]),
            opt(m.v[k]),
            opt(m.density[k]),
            m.region[k].map(|r| r.to_string()).unwrap_or_default()
        )
        .map_err(io_err(&p))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_status_is_written_as_its_string() {
        for k in RunStatus::ALL {
            let j = serde_json::to_value(&k).unwrap();
            assert_eq!(j, serde_json::json!(k.as_str()));
            assert_eq!(serde_json::from_value::<RunStatus>(j).unwrap(), k);
            assert_eq!(k.as_str().parse::<RunStatus>(), Ok(k.clone()));
        }
        assert!(RunStatus::MaxIterations == "max_iterations");
        let e = "done".parse::<RunStatus>().unwrap_err();
        assert!(e.contains("`done`") && e.contains("converged"), "{e}");
    }

    #[test]
    fn divergence_of_a_linear_field_is_exact() {
        // u = (a x + b y, c x − a' y): ∇·v = a − a' at every point, for any h
        let (a, b, c, a2) = (0.3, -0.7, 0.2, 0.1);
        let f = |x: f64, y: f64| [a * x + b * y, c * x - a2 * y];
        let h = 0.5;
        let mut nb = Vec::new();
        for &(x, y) in &[(1.0, 2.0), (-3.0, 0.5)] {
            for p in [(x + h, y), (x - h, y), (x, y + h), (x, y - h)] {
                nb.push(Some(f(p.0, p.1)));
            }
        }
        nb.extend([Some([0.0; 2]), None, Some([0.0; 2]), Some([0.0; 2])]);
        let d = divergence(&nb, h);
        assert_eq!(d.len(), 3);
        assert!((d[0].unwrap() - (a - a2)).abs() < 1e-12);
        assert!((d[1].unwrap() - (a - a2)).abs() < 1e-12);
        assert_eq!(
            d[2], None,
            "a neighbour outside every region gives no value"
        );
    }

    /// A diagonal cut through `points` (u compared with 0) with a singular point at `corner`.
    fn diagonal(points: Vec<[f64; 2]>, corner: f64, radius: f64) -> (CutStations, Cut) {
        let n = points.len();
        let st = CutStations {
            points,
            s: (0..n).map(|k| k as f64).collect(),
            reference: vec![[Some(0.0), None]; n],
            excluded: vec![false; n],
            label: "exact".into(),
        };
        let cut = Cut {
            name: "diag".into(),
            from: [0.0, 0.0],
            to: [corner, corner],
            points: n,
            reference: None,
            divergence_h: None,
            singular: Some(Singular {
                at: [corner, corner],
                radius,
            }),
        };
        (st, cut)
    }

    #[test]
    fn points_near_a_singular_corner_are_compared_apart() {
        let (st, cut) = diagonal((0..5).map(|k| [k as f64, k as f64]).collect(), 4.0, 1.5);
        let mut c = CutResult::new(&cut, &st);
        c.u = vec![0.01, -0.02, 0.0, 0.3, 0.5];
        c.compute_errors(1.0);
        let e = c.errors.unwrap();
        // [3,3] is √2 from the corner: inside the radius with [4,4]
        assert_eq!(e.compared, 3);
        assert!((e.linf - 0.02).abs() < 1e-15);
        let sg = e.singular.unwrap();
        assert_eq!(sg.compared, 2);
        assert!((sg.linf - 0.5).abs() < 1e-15);
    }

    #[test]
    fn a_value_sampled_over_a_cell_that_reaches_the_singular_radius_is_compared_apart() {
        let (st, cut) = diagonal(vec![[47.0, 47.0], [48.0, 48.0], [49.0, 49.0]], 50.0, 1.0);
        let cell = |p: [f64; 2]| Some([[p[0] - 0.8333, p[1] - 0.25], [p[0] + 0.8333, p[1] + 0.25]]);
        let mut c = CutResult::new(&cut, &st);
        c.u = vec![0.01, -0.02, 0.07];
        // a continuum value at (49, 49) is √2 from the corner: compared with the others
        c.compute_errors(1.0);
        let e = c.errors.as_ref().unwrap();
        assert_eq!((e.compared, e.singular.as_ref().unwrap().compared), (3, 0));
        // sampled over 1.67 × 0.5 cells: (49, 49)'s reaches (49.83, 49.25), 0.77 from the
        // corner; (48, 48)'s nearest point (48.83, 48.25) is 2.1 away
        c.cell = st.points.iter().map(|&p| cell(p)).collect();
        c.compute_errors(1.0);
        let e = c.errors.unwrap();
        assert_eq!(e.compared, 2);
        assert!((e.linf - 0.02).abs() < 1e-15);
        let sg = e.singular.unwrap();
        assert_eq!((sg.compared, sg.stations.clone()), (1, vec![[49.0, 49.0]]));
        assert!((sg.linf - 0.07).abs() < 1e-15);
    }

    #[test]
    fn errors_combine_the_points_standard_errors() {
        let n = 4;
        let st = CutStations {
            points: (0..n).map(|k| [0.0, k as f64]).collect(),
            s: (0..n).map(|k| k as f64).collect(),
            reference: vec![[Some(0.0), Some(0.0)]; n],
            excluded: vec![false; n],
            label: "exact".into(),
        };
        let mut c = CutResult {
            name: "profile".into(),
            st,
            u: vec![0.1, -0.1, 0.0, 0.0],
            v: vec![0.0; n],
            density: vec![Some(3.0), Some(3.0), Some(3.3), None],
            se: vec![Some(0.01), Some(0.02), Some(0.01), None],
            averaged: vec![None; n],
            region: vec![0; n],
            cell: vec![None; n],
            divergence: None,
            singular: None,
            errors: None,
        };
        let a = |w: f64, b: f64, d: f64| AveragedError {
            windows: 20,
            density: Some(d),
            window: Some(w),
            batch: Some(b),
        };
        // ⟨b²⟩ = (0.05² + 0.05² + 0.05²)/3, ⟨w²⟩ = (0.03² + 0.04² + 0.05²)/3 (continuum point 4
        // has none)
        c.averaged = vec![
            Some(a(0.03, 0.05, 0.06)),
            Some(a(0.04, 0.05, 0.03)),
            Some(a(0.05, 0.05, 0.03)),
            None,
        ];
        c.compute_errors(2.0);
        let e = c.errors.unwrap();
        let (b2, w2): (f64, f64) = (0.0025, (0.0009 + 0.0016 + 0.0025) / 3.0);
        assert!((e.profile_se_rel.unwrap() - b2.sqrt() / 2.0).abs() < 1e-12);
        assert!((e.coupling_noise_rel.unwrap() - (b2 - w2).sqrt() / 2.0).abs() < 1e-12);
        assert!((e.noise_rel.unwrap() - 0.01).abs() < 1e-12);
        // density mean 3.1: deviation of 3.3 is 0.2/3.1, the largest se 0.06/3.1
        assert!((e.density_dev.unwrap() - 0.2 / 3.1).abs() < 1e-12);
        assert!((e.density_se_rel.unwrap() - 0.06 / 3.1).abs() < 1e-12);
        assert_eq!(e.averaged_windows, Some(20));
        // the slow mode: the larger of it and the coupling noise, with the sampling error
        let mut e2 = e.clone();
        e2.set_slow_mode(Some((0.08, Some(20.0), 0.04)), 2.0);
        assert!((e2.slow_mode_rel.unwrap() - 0.04).abs() < 1e-12);
        assert_eq!(e2.slow_mode_time, Some(20.0));
        assert!((e2.total_se_rel.unwrap() - 0.01f64.hypot(0.02)).abs() < 1e-12);
        e2.set_slow_mode(None, 2.0);
        let c = e.coupling_noise_rel.unwrap();
        assert!((e2.total_se_rel.unwrap() - 0.01f64.hypot(c)).abs() < 1e-12);
    }
}
