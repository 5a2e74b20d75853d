//! Helpers for the open-boundary tests of the solver crates (feature `testing`): a case with one
//! particle region `p` inside an NS region that is the source of its coupled sides, the region
//! built by its coupled-run path ([`super::coupled::build`]), a velocity field imposed on its
//! coupled sides, and window statistics at probes, all through its [`proto::Solver`] impl;
//! and the open-box flow tests every particle solver passes with its Table 1 fluid.
//!
//! Statistical error of a probe in the flow tests: the larger of the prediction of Eqs. (1)–(2)
//! of the paper ([`se_predicted`], τ_v = [`TABLE1_TAU_V`]) and the spread of 20 window means of
//! 5 time units (≈ 11 τ_v, nearly independent); each error is bounded by 4 of them (a false
//! alarm per point ~1e-4; the seeds are fixed). Velocities are probed outside the insertion
//! layers (0.5 r_c next to each face): inside them the inserted particles are a distributed
//! source, so the mean normal velocity ramps from 0 at an inflow face to the target at the
//! layer's inner edge (docs/boundaries.md).

use super::coupled::build;
use super::fluid::ParticleFluid;
use super::testing::{assert_reproducible, state_bits};
use crate::coupled::CoupledParticles;
use crate::open_boundary::OpenBoundaryReport;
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

/// Time step of the Table 1 fluids (MD and DPD).
pub const TABLE1_DT: f64 = 0.005;
/// Number density of the Table 1 fluids.
pub const TABLE1_DENSITY: f64 = 3.0;
/// Velocity autocorrelation time τ_v of the Table 1 fluids (paper §3.1; the cases use it for
/// both).
pub const TABLE1_TAU_V: f64 = 0.45;
/// Depth (z) of the boxes of [`OpenBox::table1`].
pub const DEPTH: f64 = 4.0;

/// Predicted standard error of a probe cell's mean velocity component (Eqs. 1–2, k_BT = 1)
/// of a Table 1 fluid in a box of depth [`DEPTH`], averaged over `time`.
pub fn table1_se(cell: [f64; 2], time: f64) -> f64 {
    se_predicted(
        1.0,
        TABLE1_DENSITY,
        cell[0] * cell[1] * DEPTH,
        time,
        TABLE1_TAU_V,
    )
}

impl OpenBox {
    /// A box of the Table 1 fluid of `solver` at dt 0.005, depth [`DEPTH`], unit bins, mass-flux
    /// correction on, one thread.
    pub fn table1(
        solver: &'static str,
        x: [f64; 2],
        y: [f64; 2],
        sides: [Side; 4],
        cell: [f64; 2],
        seed: u64,
    ) -> Self {
        OpenBox {
            solver,
            fluid: "table1",
            dt: TABLE1_DT,
            x,
            y,
            sides,
            cell,
            depth: DEPTH,
            seed,
            bin_width: 1.0,
            correct: true,
            threads: 1,
        }
    }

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
            replica: 0,
            instance: case.regions[0].name.clone(),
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

/// [`assert_plug_flow_at`] at U = 0.5.
pub fn assert_plug_flow<F: ParticleFluid>(
    solver: &'static str,
    density_in_layers: bool,
) -> OpenBoundaryReport {
    assert_plug_flow_at::<F>(solver, density_in_layers, 0.5)
}

/// Plug flow u = (U, 0) through a Table 1 box [0, 10] x [0, 5] of `solver` (fluid
/// `F`), in at the left, out at the right, y periodic: velocity U and density n (±3%, the
/// uniformity goal of the open boundaries) at the probes clear of the inflow's relaxation
/// layer, r_c + U τ_v from each open side (the insertion layer of width r_c = 1 plus the
/// distance a particle travels in one velocity autocorrelation time before the fluid has
/// taken up its placement; with `density_in_layers` the density also inside it), N constant, insertions = deletions, the
/// pending balance within [`pending_bound`], the inflow count n U A T (A = 5 x 4) within that
/// bound plus 4 Poisson deviations plus the failed insertions (a failed insertion leaves its
/// particle in place: the count falls short by at most that). Returns the report for the
/// solver's own checks.
pub fn assert_plug_flow_at<F: ParticleFluid>(
    solver: &'static str,
    density_in_layers: bool,
    u0: f64,
) -> OpenBoundaryReport {
    let cell = [1.0, 5.0];
    let sides = [Side::Coupled, Side::Coupled, Side::Periodic, Side::Periodic];
    let c = OpenBox::table1(solver, [0.0, 10.0], [0.0, 5.0], sides, cell, 3).case();
    let mut r = OpenBox::region::<F>(&c);
    impose(&mut r, &c, |_, _| [u0, 0.0]);
    let n0 = r.particles();
    let (settle, windows, steps) = (2000, 20, 1000);
    r.advance(settle).unwrap_or_else(|e| panic!("advance: {e}"));
    let pts: Vec<[f64; 2]> = (0..20).map(|i| [0.25 + 0.5 * i as f64, 2.5]).collect();
    let m = measure(&mut r, &pts, windows, steps);
    let se0 = table1_se(cell, (windows as u64 * steps) as f64 * TABLE1_DT);
    let density = TABLE1_DENSITY;
    for (k, &[x, _]) in pts.iter().enumerate() {
        eprintln!(
            "x {x:.2}: u {:.4} ± {:.4}  v {:.4} ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
        let layer = 1.0 + u0 * TABLE1_TAU_V;
        let clear = (layer..=10.0 - layer).contains(&x);
        if clear || density_in_layers {
            assert!(
                (m.n[k] / density - 1.0).abs() < 0.03,
                "density {} at x = {x}",
                m.n[k]
            );
        }
        if !clear {
            continue; // sampling cell reaches into an insertion layer
        }
        let tol = |se: f64| 4.0 * se.max(se0);
        assert!(
            (m.u[k] - u0).abs() < tol(m.se_u[k]),
            "u {} at x = {x}",
            m.u[k]
        );
        assert!(m.v[k].abs() < tol(m.se_v[k]), "v {} at x = {x}", m.v[k]);
    }
    let rep = r.open_boundary_report();
    eprintln!("{rep:?}");
    assert_eq!(r.particles(), n0);
    assert_eq!(rep.inserted, rep.deleted);
    let total = settle + windows as u64 * steps;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(10, total),
        "{rep:?}"
    );
    let mu = density * u0 * 5.0 * DEPTH * total as f64 * TABLE1_DT;
    let tol = pending_bound(10, total) + 4.0 * mu.sqrt() + rep.failed_insertions as f64;
    assert!(
        (rep.net_in[0] as f64 - mu).abs() < tol,
        "{rep:?}, expected {mu}"
    );
    rep
}

/// Plane stagnation flow u = (a x, -a y), a = 0.1, on all four coupled sides of a Table 1 box
/// [-4, 4]² of `solver` (fluid `F`): inflow at the bottom and top, outflow left and right, both
/// components at every side and four coupled–coupled corners. The velocity at 5 x 5 probes up to
/// 3.25 from the centre (clear of the insertion layers [3.5, 4]) against the exact field
/// (linear, so a cell's mean is its centre value), density within ±3%, N constant, the pending
/// balance within [`pending_bound`], each face's count n a 4 x 8 x depth T (out at left and
/// right, in at bottom and top) within that bound plus 4 Poisson deviations plus the failed
/// insertions. Returns the report for the solver's own checks.
pub fn assert_stagnation_flow<F: ParticleFluid>(solver: &'static str) -> OpenBoundaryReport {
    let a = 0.1;
    let cell = [1.5, 1.5];
    let sides = [Side::Coupled; 4];
    let c = OpenBox::table1(solver, [-4.0, 4.0], [-4.0, 4.0], sides, cell, 5).case();
    let mut r = OpenBox::region::<F>(&c);
    impose(&mut r, &c, |x, y| [a * x, -a * y]);
    let (settle, windows, steps) = (2000, 20, 1000);
    r.advance(settle).unwrap_or_else(|e| panic!("advance: {e}"));
    let s = [-2.5, -1.25, 0.0, 1.25, 2.5];
    let pts: Vec<[f64; 2]> = s
        .iter()
        .flat_map(|&x| s.iter().map(move |&y| [x, y]))
        .collect();
    let m = measure(&mut r, &pts, windows, steps);
    let se0 = table1_se(cell, (windows as u64 * steps) as f64 * TABLE1_DT);
    let density = TABLE1_DENSITY;
    for (k, &[x, y]) in pts.iter().enumerate() {
        let (ue, ve) = (a * x, -a * y);
        eprintln!(
            "({x:5.2},{y:5.2}): u {:.4} ({ue:.3}) ± {:.4}  v {:.4} ({ve:.3}) ± {:.4}  n {:.4}",
            m.u[k], m.se_u[k], m.v[k], m.se_v[k], m.n[k]
        );
        let tol = |se: f64| 4.0 * se.max(se0);
        assert!(
            (m.u[k] - ue).abs() < tol(m.se_u[k]),
            "u {} at ({x}, {y})",
            m.u[k]
        );
        assert!(
            (m.v[k] - ve).abs() < tol(m.se_v[k]),
            "v {} at ({x}, {y})",
            m.v[k]
        );
        assert!(
            (m.n[k] / density - 1.0).abs() < 0.03,
            "density {} at ({x}, {y})",
            m.n[k]
        );
    }
    let rep = r.open_boundary_report();
    eprintln!("{rep:?}");
    assert_eq!(rep.particles, rep.initial_particles);
    let total = settle + windows as u64 * steps;
    let bins = 32;
    assert!(
        (rep.pending.abs() as f64) < pending_bound(bins, total),
        "{rep:?}"
    );
    let mu = density * a * 4.0 * 8.0 * DEPTH * total as f64 * TABLE1_DT;
    let tol = pending_bound(bins, total) + 4.0 * mu.sqrt() + rep.failed_insertions as f64;
    for (slot, sign) in [(0, -1.0), (1, -1.0), (2, 1.0), (3, 1.0)] {
        let q = rep.net_in[slot] as f64;
        assert!(
            (q - sign * mu).abs() < tol,
            "face {slot}: {q}, expected {}",
            sign * mu
        );
    }
    rep
}

/// A Table 1 open box [-h, h]² of `solver` (fluid `F`) in stagnation flow on four coupled sides
/// (insertions, deletions and corner exits every step) gives the same bits and report after
/// `steps` steps on 1 and 2 threads for a seed, and other bits for another; it inserted.
pub fn assert_open_box_reproducible<F: ParticleFluid>(solver: &'static str, h: f64, steps: u64) {
    assert_reproducible(|threads, seed| {
        let sides = [Side::Coupled; 4];
        let mut spec = OpenBox::table1(solver, [-h, h], [-h, h], sides, [1.5, 1.5], seed);
        spec.threads = threads;
        let c = spec.case();
        let mut r = OpenBox::region::<F>(&c);
        impose(&mut r, &c, |x, y| [0.1 * x, -0.1 * y]);
        r.advance(steps).unwrap_or_else(|e| panic!("advance: {e}"));
        let rep = r.open_boundary_report();
        assert!(rep.inserted > 0);
        (state_bits(r.system()), rep)
    });
}
