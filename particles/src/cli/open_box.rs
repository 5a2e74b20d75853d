//! Helpers for the open-boundary tests of the solver crates (feature `testing`): a case with one
//! particle region `p` inside an NS region that is the source of its coupled sides, the region
//! built by its coupled-run path ([`super::coupled::build`]), a velocity field imposed on its
//! coupled sides, and window statistics at probes, all through its [`proto::Solver`] impl.

use super::coupled::build;
use super::fluid::ParticleFluid;
use crate::coupled::CoupledParticles;
use proto::case::{Boundary, Case};
use proto::payload::{PointValue, SampleRecord};
use proto::units::UnitMap;
use proto::{Solver, SolverContext};
use std::path::Path;

/// A side of the test region.
#[derive(Clone, Copy, Debug)]
pub enum Side {
    Periodic,
    /// A wall moving with (u, v).
    Wall([f64; 2]),
    /// Coupled to the surrounding NS region.
    Coupled,
}

/// The test region: solver (`dpd`, `md`), fluid preset, time step, extent, sides (left, right,
/// bottom, top), sampling cell, depth, seed, bin width, `schedule.mass_flux_correction` and
/// threads.
#[derive(Clone, Debug)]
pub struct OpenBox {
    pub solver: &'static str,
    pub fluid: &'static str,
    pub dt: f64,
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub sides: [Side; 4],
    pub cell: [f64; 2],
    pub depth: f64,
    pub seed: u64,
    pub bin_width: f64,
    pub correct: bool,
    /// Worker threads of the region.
    pub threads: usize,
}

impl OpenBox {
    /// The case text of the box.
    pub fn case(&self) -> Case {
        let side = |s: Side| match s {
            Side::Periodic => "{ kind = \"periodic\" }".to_string(),
            Side::Wall([u, v]) => format!("{{ kind = \"wall\", velocity = [{u:?}, {v:?}] }}"),
            Side::Coupled => "{ kind = \"coupled\", source = \"ns\" }".to_string(),
        };
        let [l, r, b, t] = self.sides.map(side);
        // the NS region reaches 1 beyond each coupled side (its source must cover the side in
        // its interior) and stops at the others (a wall may not stand inside its fluid)
        let out = self
            .sides
            .map(|s| if matches!(s, Side::Coupled) { 1.0 } else { 0.0 });
        let (x, y) = (self.x, self.y);
        let text = format!(
            r#"
version = 1
name = "open-box"
velocity_scale = 1.0
[schedule]
mode = "sequential"
order = ["p", "ns"]
mass_flux_correction = {correct}
[[phase]]
name = "run"
tau = {tau:?}
max_iterations = 1
until = "iterations"
[[region]]
name = "p"
solver = "{solver}"
dt = {dt:?}
x = [{x0:?}, {x1:?}]
y = [{y0:?}, {y1:?}]
left = {l}
right = {r}
bottom = {b}
top = {t}
[region.particles]
fluid = "{fluid}"
depth = {depth:?}
seed = {seed}
bin_width = {bw:?}
sample_cell = [{c0:?}, {c1:?}]
threads = {threads}
[[region]]
name = "ns"
solver = "ns"
dt = {tau:?}
x = [{nx0:?}, {nx1:?}]
y = [{ny0:?}, {ny1:?}]
nu = 1.0
left = {{ kind = "wall" }}
right = {{ kind = "wall" }}
bottom = {{ kind = "wall" }}
top = {{ kind = "wall" }}
ns = {{ nx = 8, ny = 8 }}
"#,
            correct = self.correct,
            tau = 100.0 * self.dt,
            solver = self.solver,
            dt = self.dt,
            x0 = x[0],
            x1 = x[1],
            y0 = y[0],
            y1 = y[1],
            fluid = self.fluid,
            depth = self.depth,
            seed = self.seed,
            bw = self.bin_width,
            c0 = self.cell[0],
            c1 = self.cell[1],
            threads = self.threads,
            nx0 = x[0] - out[0],
            nx1 = x[1] + out[1],
            ny0 = y[0] - out[2],
            ny1 = y[1] + out[3],
        );
        Case::from_toml(&text, Path::new("open-box.toml"))
            .unwrap_or_else(|e| panic!("test case: {e}\n{text}"))
    }

    /// The region of `case` (made by [`OpenBox::case`]) as a coupled run builds it.
    pub fn region<F: ParticleFluid>(case: &Case) -> CoupledParticles<F::Force> {
        let ctx = SolverContext {
            case,
            region: &case.regions[0],
            region_index: 0,
            units: UnitMap::IDENTITY,
            region_units: case.units,
            out_dir: None,
            run_id: "open-box",
        };
        build::<F>(&ctx).unwrap_or_else(|e| panic!("region: {e}"))
    }
}

/// Impose `field(x, y) = [u, v]` at 41 points along every coupled side of the region.
pub fn impose<S: Solver>(r: &mut S, case: &Case, field: impl Fn(f64, f64) -> [f64; 2]) {
    let reg = &case.regions[0];
    for side in 0..4 {
        if !matches!(reg.side(proto::Side::ALL[side]), Boundary::Coupled { .. }) {
            continue;
        }
        let (p0, p1) = reg.side_segment(side);
        let pts: Vec<PointValue> = (0..41)
            .map(|k| {
                let t = k as f64 / 40.0;
                let (x, y) = (p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]));
                let [u, v] = field(x, y);
                PointValue { x, y, u, v }
            })
            .collect();
        r.set_boundary(side, &pts)
            .unwrap_or_else(|e| panic!("boundary {side}: {e}"));
    }
}

/// Per probe: means of u, v and the number density over the windows, and the standard errors
/// of u and v from the spread of the window means.
#[derive(Clone, Debug)]
pub struct Measured {
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub n: Vec<f64>,
    pub se_u: Vec<f64>,
    pub se_v: Vec<f64>,
}

/// Run `windows` windows of `steps` steps, sampling `pts` at the end of each.
pub fn measure<S: Solver>(r: &mut S, pts: &[[f64; 2]], windows: usize, steps: u64) -> Measured {
    const SET: u32 = 7;
    r.define_probes(SET, pts)
        .unwrap_or_else(|e| panic!("probes: {e}"));
    let mut all: Vec<Vec<SampleRecord>> = Vec::new();
    let mut out = Vec::new();
    for _ in 0..windows {
        r.begin_window();
        r.advance(steps).unwrap_or_else(|e| panic!("advance: {e}"));
        r.sample(SET, &mut out)
            .unwrap_or_else(|e| panic!("sample: {e}"));
        all.push(out.clone());
    }
    let w = windows as f64;
    let stat = |f: fn(&SampleRecord) -> f64| -> (Vec<f64>, Vec<f64>) {
        (0..pts.len())
            .map(|k| {
                let m = all.iter().map(|s| f(&s[k])).sum::<f64>() / w;
                let var = all.iter().map(|s| (f(&s[k]) - m).powi(2)).sum::<f64>() / (w - 1.0);
                (m, (var / w).sqrt())
            })
            .unzip()
    };
    let (u, se_u) = stat(|s| s.u);
    let (v, se_v) = stat(|s| s.v);
    let (n, _) = stat(|s| s.density);
    Measured {
        u,
        v,
        n,
        se_u,
        se_v,
    }
}

/// Standard error of a cell's mean velocity component predicted by Eqs. (1)–(2) of the paper:
/// N_c = n V_c particles averaged over `time` with autocorrelation time τ_v give
/// N_c time / (2 τ_v) independent samples of variance k_BT.
pub fn se_predicted(kbt: f64, density: f64, cell_volume: f64, time: f64, tau_v: f64) -> f64 {
    (kbt / (density * cell_volume * time / (2.0 * tau_v))).sqrt()
}

/// Four standard deviations of the pending flux balance after `steps`: it changes each step
/// by the stochastic roundings of all `bins` (variance ≤ 1/4 each), a random walk.
pub fn pending_bound(bins: usize, steps: u64) -> f64 {
    4.0 * (bins as f64 * steps as f64 / 4.0).sqrt()
}
