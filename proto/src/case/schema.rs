//! Serde schema of the case file. Unknown keys are rejected everywhere.

use super::solver_name::SolverName;
use crate::side::Side;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::PathBuf;

/// Exactly two numbers: a list of any other length is an error, not truncated or padded.
fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v: Vec<f64> = Vec::deserialize(d)?;
    <[f64; 2]>::try_from(v.as_slice())
        .map_err(|_| serde::de::Error::invalid_length(v.len(), &"exactly two numbers, [a, b]"))
}

/// One coupled run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case-file format version; must equal [`super::CASE_VERSION`].
    pub version: u32,
    /// Short name, used for the run folder.
    pub name: String,
    /// Free text shown by `coupler check`.
    #[serde(default)]
    pub description: String,
    /// Velocity scale U (wall or lid speed, or the exact maximum) that relative errors and the
    /// steady-state residual are measured against, in case units.
    pub velocity_scale: f64,
    /// The case's common units (ARCHITECTURE.md §4); regions without their own units use these.
    #[serde(default)]
    pub units: Units,
    /// How and in which order regions advance.
    pub schedule: Schedule,
    /// Phases run one after the other (transient, refinement, averaging).
    #[serde(rename = "phase")]
    pub phases: Vec<Phase>,
    /// The subdomains.
    #[serde(rename = "region")]
    pub regions: Vec<Region>,
    /// Lines along which the result is sampled, written and compared.
    #[serde(default, rename = "cut")]
    pub cuts: Vec<Cut>,
    /// Rectangles over which the sampled fields are written as a grid and drawn as contours.
    #[serde(default, rename = "map")]
    pub maps: Vec<FieldMap>,
    /// Length L that plots divide coordinates by (velocities by `velocity_scale`), as the
    /// paper's figures do; absent: plots in case units.
    #[serde(default)]
    pub length_scale: Option<f64>,
    /// Bounds on the particle regions' health (docs/health.md).
    #[serde(default)]
    pub health: HealthBounds,
    /// Where the case was read from (not part of the file).
    #[serde(skip)]
    pub source_path: PathBuf,
    /// `KEY=VALUE` overrides applied on top of the file (not part of the file); solvers get
    /// the same overrides so that every process sees the same case.
    #[serde(skip)]
    pub overrides: Vec<String>,
}

/// Bounds on the health of every particle region (docs/health.md). A phase whose health is
/// outside them is never reported as converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HealthBounds {
    /// Largest |⟨k_BT⟩/k_BT₀ − 1| of a phase's mean kinetic temperature (k_BT₀ the fluid's).
    #[serde(default = "default_temperature_tolerance")]
    pub temperature_tolerance: f64,
    /// Largest block number density over the region's mean density.
    #[serde(default = "default_density_max")]
    pub density_max: f64,
    /// Largest |N/N₀ − 1| of the particle number over a phase (insertion balance).
    #[serde(default = "default_particle_drift")]
    pub particle_drift: f64,
    /// Largest fraction of a phase's insertions the region could not place (failed / asked):
    /// the share of the imposed normal flux that was not delivered.
    #[serde(default = "default_insertion_failures")]
    pub insertion_failures: f64,
    /// A breach stops the run (an error naming region, quantity, value, bound, iteration)
    /// instead of only marking the result.
    #[serde(default)]
    pub stop: bool,
}

impl Default for HealthBounds {
    fn default() -> Self {
        HealthBounds {
            temperature_tolerance: default_temperature_tolerance(),
            density_max: default_density_max(),
            particle_drift: default_particle_drift(),
            insertion_failures: default_insertion_failures(),
            stop: false,
        }
    }
}

fn default_temperature_tolerance() -> f64 {
    0.1
}
fn default_density_max() -> f64 {
    2.0
}
fn default_particle_drift() -> f64 {
    0.1
}
fn default_insertion_failures() -> f64 {
    0.05
}

/// Characteristic length L and kinematic viscosity ν of a unit system (Eq. 13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    /// Characteristic length L in this unit system.
    #[serde(default = "one")]
    pub length: f64,
    /// Kinematic viscosity ν in this unit system.
    #[serde(default = "one")]
    pub nu: f64,
}

impl Default for Units {
    fn default() -> Self {
        Units {
            length: 1.0,
            nu: 1.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

/// Exchange pattern of the Schwarz iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Regions advance one after the other in `order`; each region's outgoing values are
    /// extracted right after it advances.
    Sequential,
    /// All regions advance together on the last exchanged values.
    Concurrent,
}

/// Scheduling of the exchanges.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Sequential or concurrent.
    pub mode: Mode,
    /// Region names in the order they advance (every region exactly once).
    pub order: Vec<String>,
    /// Under-relaxation ω of boundary values: b ← (1−ω) b + ω b_new, 0 < ω ≤ 1.
    #[serde(default = "one")]
    pub relaxation: f64,
    /// Correct boundary values extracted from particles so that the net mass flux through a
    /// closed region's coupled boundary is zero.
    #[serde(default)]
    pub mass_flux_correction: bool,
    /// A solver that sends nothing (not even a heartbeat) for this long is declared hung.
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
    /// Time a solver may take from launch to `ready`.
    #[serde(default = "default_startup")]
    pub startup_timeout_s: f64,
    /// Gain β of the zero-overlap interfaces: the interface stress is updated every exchange by
    /// τ ← τ + β Δv_t (stress per velocity; case units).
    #[serde(default = "one")]
    pub interface_gain: f64,
    /// Acceleration of the Schwarz fixed point on exchanges from continuum regions.
    #[serde(default)]
    pub acceleration: Acceleration,
    /// Start every region from the steady Navier–Stokes solution over the union of the regions
    /// (one NS region, the case's ν), computed by the coupler before the run.
    #[serde(default)]
    pub warm_start: bool,
}

fn default_timeout() -> f64 {
    4.0
}
fn default_startup() -> f64 {
    60.0
}

/// Acceleration of the Schwarz fixed point (`schedule.acceleration`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Acceleration {
    /// Plain under-relaxation with `schedule.relaxation`.
    #[default]
    None,
    /// Aitken's Δ² ω for the values one sweep hands to the next (the lagged exchanges).
    Aitken,
    /// Interface quasi-Newton with a least-squares inverse Jacobian (IQN-ILS) on the lagged
    /// exchanges' values.
    #[serde(rename = "iqn-ils")]
    IqnIls,
}

/// When a phase ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Until {
    /// When the boundary values stop changing (judged against the statistical noise).
    Steady,
    /// After exactly `max_iterations`.
    Iterations,
    /// Particle transients: when the mean of the last `window` exchange windows of every
    /// particle-sampled boundary value no longer differs from the mean of the `window` before
    /// by more than `tolerance` (relative to `velocity_scale`) plus 3 of its standard errors
    /// (RMS over the points; the scatter from successive windows). Judged from `2 window`
    /// exchanges of the phase on, and after `min_iterations`.
    Settled,
}

/// One phase of the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Name shown in the progress bar and summary.
    pub name: String,
    /// Time between exchanges τ (case time units); an integer multiple of every region's dt.
    /// May be left out with `target_ev`, which then sets it.
    #[serde(default)]
    pub tau: f64,
    /// Target relative statistical error E_v of one exchange window's particle samples (Eqs.
    /// 1–2): the coupler sets τ to the smallest common multiple of the regions' dt whose
    /// windows reach it in every particle region that states its τ_v (replacing a given τ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_ev: Option<f64>,
    /// Upper bound on Schwarz iterations in this phase.
    pub max_iterations: u64,
    /// Lower bound on iterations before steadiness is judged.
    #[serde(default)]
    pub min_iterations: u64,
    /// End condition.
    #[serde(default = "default_until")]
    pub until: Until,
    /// Steady when the largest boundary-value change per iteration, relative to
    /// `velocity_scale`, stays below this (plus the statistical noise) for `window` iterations.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Consecutive iterations that must satisfy the steadiness test (`steady`), or the block
    /// length in exchanges (`settled`).
    #[serde(default = "default_window")]
    pub window: u64,
    /// Accumulate samples across the iterations of this phase (final averaging).
    #[serde(default)]
    pub average: bool,
    /// What an averaging phase sends the neighbouring regions as boundary values taken from
    /// particle regions (only with `average = true`; default `"window"`, see
    /// [`Phase::boundary_values`]).
    #[serde(
        default,
        rename = "boundary_values",
        skip_serializing_if = "Option::is_none"
    )]
    pub boundary_values_key: Option<BoundaryValues>,
}

impl Phase {
    /// τ is left to the coupler: `target_ev` without a τ (it sets one before the run).
    pub fn tau_pending(&self) -> bool {
        self.target_ev.is_some() && self.tau == 0.0
    }

    /// The boundary values of the phase: the `boundary_values` key, else
    /// [`BoundaryValues::Window`] (what a phase without averaging sends anyway).
    pub fn boundary_values(&self) -> BoundaryValues {
        self.boundary_values_key.unwrap_or_default()
    }
}

/// Boundary values an averaging phase sends from particle regions to their neighbours.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundaryValues {
    /// The running averages since the start of the phase, as the regions send them: the
    /// boundary values settle with the average, and the slow Schwarz mode stays in the state
    /// the phase started from, and the averaged profile with it (its run-to-run scatter is
    /// the mode's sd, `slow_mode_rel`).
    Running,
    /// Each exchange window's own values (recovered from consecutive running averages), as
    /// outside averaging: the Schwarz iteration goes on as before and the average over the
    /// windows averages its slow mode down too. The final profile is still the running average.
    /// The default: over 8 seeds of the test-sized channels it gave 0.61–0.68 of the RMS error
    /// of `Running` (docs/results.md).
    #[default]
    Window,
}

fn default_until() -> Until {
    Until::Steady
}
fn default_tolerance() -> f64 {
    1e-6
}
fn default_window() -> u64 {
    3
}

/// One subdomain, a rectangle [x0,x1]×[y0,y1] in case coordinates.
///
/// The keys of every region, which this crate reads and checks: `name`, `solver`, `binary`,
/// `dt`, `x`, `y`, `left`, `right`, `bottom`, `top`, `body_force`, `units`, `initial`,
/// `replicas` and `exclude` (also read where case format 1 wrote it, as `ns.exclude`). Every other key is the
/// solver's own
/// ([`Region::solver_keys`]): `nu` and `ns` of the `ns` model, `particles` of `dpd` and `md`,
/// whatever a third-party solver takes. The solver parses and checks those itself (`SOLVER
/// validate`, docs/protocol.md §1), so an unknown key is refused by the region's solver.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Region {
    /// Unique name; also the channel scope `td/<run>/<name>/...`.
    pub name: String,
    /// Solver name: `ns`, `dpd`, `md`, or a third-party solver's (which needs `binary`).
    pub solver: SolverName,
    /// Executable to launch instead of the known solver's (relative to the case file or on
    /// PATH); required for a third-party solver.
    #[serde(default)]
    pub binary: Option<String>,
    /// Time step (region time units).
    pub dt: f64,
    /// Extent in x, case units.
    #[serde(deserialize_with = "pair")]
    pub x: [f64; 2],
    /// Extent in y, case units.
    #[serde(deserialize_with = "pair")]
    pub y: [f64; 2],
    /// Side x = x0.
    pub left: Boundary,
    /// Side x = x1.
    pub right: Boundary,
    /// Side y = y0.
    pub bottom: Boundary,
    /// Side y = y1.
    pub top: Boundary,
    /// Body force per unit mass (acceleration), case units.
    #[serde(default, deserialize_with = "pair")]
    pub body_force: [f64; 2],
    /// Own unit system (Eq. 13); absent = the case's units.
    #[serde(default)]
    pub units: Option<Units>,
    /// Velocity field the region starts from instead of rest ([`crate::initial_field`]).
    #[serde(default)]
    pub initial: Option<InitialFile>,
    /// Independent copies of the region, one process each with its own seed, whose samples the
    /// coupler averages (a particle region only; 1 = the region alone).
    #[serde(default = "one_replica")]
    pub replicas: u32,
    /// The solver's own keys, as written (every key of the region not listed above).
    #[serde(flatten)]
    pub solver_keys: toml::Table,
    /// A rectangle cut out of the region, `exclude = { x, y, boundary }` (case units).
    #[serde(default, rename = "exclude")]
    pub excluded: Option<Exclude>,
    /// The key the excluded rectangle was written as: `exclude`, or `ns.exclude` (case format
    /// 1, where it stays among the solver keys).
    #[serde(skip)]
    pub exclude_written_as: &'static str,
}

fn one_replica() -> u32 {
    1
}

/// `initial = { file = "field.csv", nu = 0.576 }`: the CSV of [`crate::initial_field`],
/// relative to the case file, and optionally the kinematic viscosity ν (case units) of the
/// flow it holds, from which a particle region starts its boundary forces at the stress
/// ρ ν ∂u_t/∂n of that flow instead of at zero.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Path of the field file.
    pub file: String,
    /// ν of the flow in the file (case units).
    #[serde(default)]
    pub nu: Option<f64>,
}

/// Sides of a rectangular region, in the order used for boundary indices.
pub const SIDES: [&str; 4] = Side::NAMES;

impl Region {
    /// Name of replica `k`'s process: its channel scope, log and checkpoint file. Replica 0 is
    /// the region's own name; replica k ≥ 1 is `NAME.rK` (a `.` is not allowed in a region name).
    pub fn instance_name(&self, k: u32) -> String {
        if k == 0 {
            self.name.clone()
        } else {
            format!("{}.r{k}", self.name)
        }
    }

    /// Boundary of a side.
    pub fn side(&self, s: Side) -> &Boundary {
        match s {
            Side::Left => &self.left,
            Side::Right => &self.right,
            Side::Bottom => &self.bottom,
            Side::Top => &self.top,
        }
    }
    /// End points of side `i` in case coordinates, in increasing along-side coordinate.
    pub fn side_segment(&self, i: usize) -> ([f64; 2], [f64; 2]) {
        let [x0, x1] = self.x;
        let [y0, y1] = self.y;
        match i {
            0 => ([x0, y0], [x0, y1]),
            1 => ([x1, y0], [x1, y1]),
            2 => ([x0, y0], [x1, y0]),
            _ => ([x0, y1], [x1, y1]),
        }
    }
    /// Whether (x, y) lies in the closed rectangle (with a small tolerance) and not strictly
    /// inside its excluded rectangle.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let e = 1e-9
            * (self.x[1] - self.x[0])
                .abs()
                .max(self.y[1] - self.y[0])
                .max(1.0);
        let excluded = self.exclude().is_some_and(|x| {
            p[0] > x.x[0] + e && p[0] < x.x[1] - e && p[1] > x.y[0] + e && p[1] < x.y[1] - e
        });
        p[0] >= self.x[0] - e
            && p[0] <= self.x[1] + e
            && p[1] >= self.y[0] - e
            && p[1] <= self.y[1] + e
            && !excluded
    }
    /// The excluded rectangle of the region (`exclude`).
    pub fn exclude(&self) -> Option<&Exclude> {
        self.excluded.as_ref()
    }
    /// The full key of sub-key `k` of the excluded rectangle of region `index` (this one), as
    /// the case file wrote it: `region[i] (name).exclude.k` or `….ns.exclude.k`.
    pub fn exclude_key(&self, index: usize, k: &str) -> String {
        let at = if self.exclude_written_as.is_empty() {
            "exclude"
        } else {
            self.exclude_written_as
        };
        format!("region[{index}] ({}).{at}.{k}", self.name)
    }
    /// The boundaries of the region: the four sides (0 left, 1 right, 2 bottom, 3 top), then
    /// [`INNER_BASE`] + e for each edge e of the excluded rectangle that lies inside the region.
    pub fn boundary_indices(&self) -> Vec<usize> {
        let mut v = vec![0, 1, 2, 3];
        if let Some(x) = self.exclude() {
            let e = 1e-9 * (self.x[1] - self.x[0]).max(self.y[1] - self.y[0]).max(1.0);
            let inside = [
                x.x[0] > self.x[0] + e,
                x.x[1] < self.x[1] - e,
                x.y[0] > self.y[0] + e,
                x.y[1] < self.y[1] - e,
            ];
            v.extend((0..4).filter(|&k| inside[k]).map(|k| INNER_BASE + k));
        }
        v
    }
    /// Boundary `i` of [`Region::boundary_indices`]: a side, or the inner boundary.
    pub fn boundary(&self, i: usize) -> &Boundary {
        match self.exclude() {
            Some(x) if i >= INNER_BASE => &x.boundary,
            _ => self.side(Side::ALL[i.min(3)]),
        }
    }
    /// End points of boundary `i`, in increasing along-side coordinate.
    pub fn boundary_segment(&self, i: usize) -> ([f64; 2], [f64; 2]) {
        match self.exclude() {
            Some(x) if i >= INNER_BASE => {
                let [x0, x1] = x.x;
                let [y0, y1] = x.y;
                match i - INNER_BASE {
                    0 => ([x0, y0], [x0, y1]),
                    1 => ([x1, y0], [x1, y1]),
                    2 => ([x0, y0], [x1, y0]),
                    _ => ([x0, y1], [x1, y1]),
                }
            }
            _ => self.side_segment(i),
        }
    }
    /// Outward unit normal of the region's fluid on boundary `i` (on an inner edge it points
    /// into the excluded rectangle).
    pub fn boundary_normal(&self, i: usize) -> [f64; 2] {
        if i >= INNER_BASE {
            let m = Side::ALL[(i - INNER_BASE).min(3)].outward_normal();
            [-m[0], -m[1]]
        } else {
            Side::ALL[i.min(3)].outward_normal()
        }
    }
    /// Name of boundary `i`: `left` … `top`, `exclude.left` … `exclude.top`.
    pub fn boundary_name(i: usize) -> String {
        if i >= INNER_BASE {
            format!("exclude.{}", SIDES[(i - INNER_BASE).min(3)])
        } else {
            SIDES[i.min(3)].to_string()
        }
    }
    /// Distance from an inside point to the nearest coupled side or coupled inner boundary (∞ if
    /// none): used to pick the region that owns a point where regions overlap (the most
    /// interior one).
    pub fn distance_to_coupled(&self, p: [f64; 2]) -> f64 {
        let d = [
            p[0] - self.x[0],
            self.x[1] - p[0],
            p[1] - self.y[0],
            self.y[1] - p[1],
        ];
        Side::ALL
            .into_iter()
            .filter(|&s| matches!(self.side(s), Boundary::Coupled { .. }))
            .map(|s| d[s.index()])
            .fold(f64::INFINITY, f64::min)
            .min(match self.exclude() {
                Some(x) if matches!(x.boundary, Boundary::Coupled { .. }) => {
                    // distance to the excluded rectangle
                    let dx = (x.x[0] - p[0]).max(p[0] - x.x[1]).max(0.0);
                    let dy = (x.y[0] - p[1]).max(p[1] - x.y[1]).max(0.0);
                    dx.hypot(dy)
                }
                _ => f64::INFINITY,
            })
    }
    /// Units of this region (its own or the case's).
    pub fn units_or(&self, case_units: Units) -> Units {
        self.units.unwrap_or(case_units)
    }
}

/// Boundary condition on one side of a region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Boundary {
    /// Periodic (must be paired with the opposite side).
    Periodic,
    /// Solid wall moving with the given velocity (case units).
    Wall {
        /// Wall velocity [u, v].
        #[serde(default, deserialize_with = "pair")]
        velocity: [f64; 2],
    },
    /// Zero-overlap interface with another particle region (paper §3.3): both sides reflect
    /// particles here; the coupler drives the velocity jump Δv_t = v_this − v_partner to zero with
    /// equal and opposite tangential stresses on the two sides.
    Interface {
        /// The region on the other side; its facing side must be an interface back to this one.
        partner: String,
        /// Exchange points along the interface (default 33).
        #[serde(default)]
        points: Option<usize>,
    },
    /// Dirichlet values exchanged through the coupler from `source`'s interior.
    Coupled {
        /// Region whose interior covers this side.
        source: String,
        /// Number of equally spaced exchange points along the side (default 33).
        #[serde(default)]
        points: Option<usize>,
    },
}

/// A rectangle cut out of an NS region, on the region's grid lines. Its edges that lie inside
/// the region are the region's inner boundary, boundary indices [`INNER_BASE`] + 0..4 for the
/// rectangle's left, right, bottom and top edges; edges on the region's sides are part of
/// those sides.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Exclude {
    /// Extent in x, case units.
    pub x: [f64; 2],
    /// Extent in y, case units.
    pub y: [f64; 2],
    /// The inner boundary: `wall` (default: at rest) or `coupled` (from `source`'s interior).
    #[serde(default = "wall_at_rest")]
    pub boundary: Boundary,
}

fn wall_at_rest() -> Boundary {
    Boundary::Wall {
        velocity: [0.0, 0.0],
    }
}

/// Boundary index of the excluded rectangle's left edge; right, bottom and top follow.
pub const INNER_BASE: usize = 4;

/// A straight line along which the result is reported.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cut {
    /// Name; the run writes `<name>.csv` and `<name>.png`.
    pub name: String,
    /// Start point (case coordinates).
    #[serde(deserialize_with = "pair")]
    pub from: [f64; 2],
    /// End point.
    #[serde(deserialize_with = "pair")]
    pub to: [f64; 2],
    /// Equally spaced sample points (ignored where a file reference gives its own stations).
    #[serde(default = "default_cut_points")]
    pub points: usize,
    /// What the result is compared with.
    #[serde(default)]
    pub reference: Option<Reference>,
    /// Also write ∇·v = ∂u/∂x + ∂v/∂y along the cut, by central differences of the sampled
    /// velocity over ±h (case units) in x and in y.
    #[serde(default)]
    pub divergence_h: Option<f64>,
    /// A singular point (a lid corner): the cut's values taken within `radius` of it are
    /// compared and reported on their own, not in the cut's L∞ and L2. A particle region's
    /// value is taken over its sampling cell, so it counts when the cell reaches within
    /// `radius`; a continuum value when its station does.
    #[serde(default)]
    pub singular: Option<Singular>,
}

/// A singular point of the flow and the radius around it reported apart.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Singular {
    /// Position (case coordinates).
    #[serde(deserialize_with = "pair")]
    pub at: [f64; 2],
    /// Radius (case units), e.g. one cutoff r_c of the particle region there.
    pub radius: f64,
}

/// A rectangle sampled on an nx × ny grid of cell centres: `<name>.csv` (x, y, u, v, density)
/// and `<name>.png` (contours of the density normalised by its median, where particles are
/// sampled, else of the speed).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldMap {
    /// Name; the run writes `<name>.csv` and `<name>.png`.
    pub name: String,
    /// x extent (case coordinates).
    #[serde(deserialize_with = "pair")]
    pub x: [f64; 2],
    /// y extent.
    #[serde(deserialize_with = "pair")]
    pub y: [f64; 2],
    /// Grid cells along x.
    pub nx: usize,
    /// Grid cells along y.
    pub ny: usize,
}

fn default_cut_points() -> usize {
    65
}

/// Reference solution along a cut.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Reference {
    /// Steady plane Couette u = u0 + (u1−u0)(y−y0)/(y1−y0), v = 0.
    Couette {
        /// Lower wall position.
        y0: f64,
        /// Upper wall position.
        y1: f64,
        /// Lower wall speed.
        u0: f64,
        /// Upper wall speed.
        u1: f64,
    },
    /// Steady Couette flow of two fluid layers of equal density, [y0, yi] with viscosity
    /// `nu_lower` and [yi, y1] with `nu_upper`: continuous velocity and shear stress, so
    /// u is piecewise linear with slopes in the ratio nu_upper : nu_lower.
    CouetteTwoLayer {
        /// Lower wall.
        y0: f64,
        /// Interface.
        yi: f64,
        /// Upper wall.
        y1: f64,
        /// Lower wall speed.
        u0: f64,
        /// Upper wall speed.
        u1: f64,
        /// Viscosity of the lower layer.
        nu_lower: f64,
        /// Viscosity of the upper layer.
        nu_upper: f64,
    },
    /// Steady body-force Poiseuille u = g (y−y0)(y1−y) / (2ν), v = 0.
    Poiseuille {
        /// Lower wall position.
        y0: f64,
        /// Upper wall position.
        y1: f64,
        /// Body force per unit mass.
        g: f64,
        /// Kinematic viscosity.
        nu: f64,
    },
    /// Tabulated CSV (`# source:` line, header row); the cut is sampled at the file's stations.
    File {
        /// CSV path relative to the case file.
        path: String,
        /// Which case coordinate the station column gives (`x` or `y`); the other is taken
        /// from the cut line.
        coordinate: String,
        /// Column holding the station coordinate (default: `<coordinate>_exact` if present,
        /// else `<coordinate>`).
        #[serde(default)]
        station_column: Option<String>,
        /// Column holding the velocity component.
        column: String,
        /// Which component the column is (`u` or `v`).
        component: String,
        /// Case length per file length unit.
        #[serde(default = "one")]
        length_scale: f64,
        /// Case velocity per file velocity unit.
        #[serde(default = "one")]
        velocity_scale: f64,
        /// Stations to leave out of pass/fail (file coordinates), e.g. disputed entries.
        #[serde(default)]
        exclude: Vec<f64>,
    },
    /// Another case (e.g. a single-domain NS run); its cut of the same name is the reference.
    Case {
        /// Case file path relative to this case file.
        path: String,
    },
}
