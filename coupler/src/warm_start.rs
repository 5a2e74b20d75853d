//! Warm start (`schedule.warm_start = true`): before the run, one Navier–Stokes region over the
//! union of the case's regions is run to steady state, and every region of the case starts from
//! its velocity field (`region.<name>.initial`, [`proto::initial_field`]) instead of from rest.
//!
//! The union must be a rectangle (the regions cover their bounding box). Its sides take the
//! conditions of the regions' sides that lie on it (walls with their velocities, or periodic);
//! the viscosity is the first NS region's, in case units; the body force is the regions' (they
//! must agree); the grid spacing along each axis is the finest NS region's.

use crate::error::{CouplerError, Result};
use crate::output::WarmStartReport;
use crate::run_options::RunOptions;
use crate::solvers::Solvers;
use proto::case::{Boundary, Case, SolverKind, CASE_VERSION};
use proto::initial_field::VelocityField;
use proto::solver::RegionInfo;
use proto::Side;
use std::fmt::Write as _;
use std::path::Path;

/// Advective Courant number V dt / h of the warm-start run.
const COURANT: f64 = 0.4;
/// Steady when no sampled value changes by more than this per τ, relative to the velocity scale
/// (τ a tenth of the slowest viscous time, so the field is within ~10× this of steady).
const TOLERANCE: f64 = 1e-4;
/// Exchange windows of the warm-start run at most.
const MAX_ITERATIONS: u64 = 300;
/// Most cells along a side of the warm-start grid.
const MAX_CELLS: usize = 400;

/// The case with every region's `initial` set, and what the warm start did.
pub struct WarmStart {
    /// The case to run (the original with `region.<name>.initial` overrides).
    pub case: Case,
    /// For `summary.json`.
    pub report: WarmStartReport,
}

fn bad(reason: impl Into<String>) -> CouplerError {
    CouplerError::WarmStart {
        reason: reason.into(),
    }
}

fn invalid(case: &Case, reason: impl Into<String>) -> CouplerError {
    CouplerError::Proto(proto::ProtoError::CaseInvalid {
        path: case.source_path.clone(),
        key: "schedule.warm_start".into(),
        reason: reason.into(),
    })
}

/// Whether a warm start can be made for `case` (when it asks for one), before anything runs;
/// the line `coupler check` prints about it.
pub fn check(case: &Case, solvers: &Solvers) -> Result<Option<String>> {
    if !case.schedule.warm_start {
        return Ok(None);
    }
    let u = Union::of(case, &solvers.info)?;
    Ok(Some(format!(
        "warm start: NS over [{}, {}]×[{}, {}] on {}×{} cells, ν = {}, dt = {:.4}, steady within {TOLERANCE:e} U per τ = {:.4} (at most {MAX_ITERATIONS} windows)\n",
        u.x[0], u.x[1], u.y[0], u.y[1], u.nx, u.ny, u.nu, u.dt, u.tau
    )))
}

/// Run the warm start of `case` into `out/warm-start` when the case asks for one.
pub fn prepare(
    case: &Case,
    solvers: &Solvers,
    out: &Path,
    opts: &RunOptions,
) -> Result<Option<WarmStart>> {
    if !case.schedule.warm_start {
        return Ok(None);
    }
    let union = Union::of(case, &solvers.info)?;
    let dir = out.join("warm-start");
    std::fs::create_dir_all(&dir).map_err(|e| CouplerError::Output {
        path: dir.clone(),
        reason: e.to_string(),
    })?;
    let case_path = dir.join("case.toml");
    let text = union.case_toml(case);
    std::fs::write(&case_path, &text).map_err(|e| CouplerError::Output {
        path: case_path.clone(),
        reason: e.to_string(),
    })?;
    let wc =
        Case::load(&case_path).map_err(|e| bad(format!("the derived case is invalid: {e}")))?;
    let overrides = case
        .regions
        .iter()
        .find(|r| r.solver == SolverKind::Ns)
        .and_then(|r| opts.overrides.iter().find(|(n, _)| *n == r.name))
        .map(|(_, p)| vec![("warm".to_string(), p.clone())])
        .unwrap_or_default();
    let run_dir = dir.join("run");
    let wopts = opts.sub_run(run_dir.clone(), overrides);
    eprintln!(
        "warm start: NS over [{}, {}]×[{}, {}] on {}×{} cells, ν = {} ({})",
        union.x[0],
        union.x[1],
        union.y[0],
        union.y[1],
        union.nx,
        union.ny,
        union.nu,
        dir.display()
    );
    let outcome = crate::run_single::run_in(&wc, &run_dir, &wopts)
        .map_err(|e| bad(format!("the warm-start run failed: {e}")))?;
    let rep = &outcome.report;
    if rep.status != "converged" {
        eprintln!(
            "warning: the warm start ended `{}` after {} iterations; the run starts from it anyway",
            rep.status, rep.iterations
        );
    }
    let map = rep
        .maps
        .iter()
        .find(|m| m.name == "field")
        .ok_or_else(|| bad("the warm-start run sampled no field"))?;
    let field_path = dir.join("field.csv");
    std::fs::write(&field_path, union.field_csv(map)?).map_err(|e| CouplerError::Output {
        path: field_path.clone(),
        reason: e.to_string(),
    })?;
    let abs = std::fs::canonicalize(&field_path).unwrap_or(field_path.clone());
    let file = abs.to_string_lossy().to_string();
    if file.contains('"') || file.contains('\\') {
        return Err(bad(format!(
            "the run folder's path {file} holds a quote or backslash, which a case value cannot carry"
        )));
    }
    let mut sets = case.overrides.clone();
    for r in &case.regions {
        sets.push(format!(
            "region.{}.initial={{file=\"{file}\", nu={:e}}}",
            r.name, union.nu
        ));
    }
    // the case keeps what the coupler set in memory (a probe's phases); only the regions'
    // `initial` comes from the file read with the new keys
    let warmed = case.with_sets(sets, |warmed, reloaded| {
        for (r, w) in warmed.regions.iter_mut().zip(&reloaded.regions) {
            r.initial = w.initial.clone();
        }
    })?;
    Ok(Some(WarmStart {
        case: warmed,
        report: WarmStartReport {
            folder: run_dir,
            nx: union.nx,
            ny: union.ny,
            nu: union.nu,
            dt: union.dt,
            tau: union.tau,
            iterations: rep.iterations,
            status: rep.status.clone(),
            wall_s: rep.wall_s,
        },
    }))
}

/// The union of a case's regions as one NS region.
struct Union {
    x: [f64; 2],
    y: [f64; 2],
    sides: [Boundary; 4],
    body_force: [f64; 2],
    nu: f64,
    nx: usize,
    ny: usize,
    dt: f64,
    tau: f64,
}

impl Union {
    /// The union of `case`'s regions, with ν and the finest grid spacing of its NS regions
    /// as their solvers describe them (`info`, in region order).
    fn of(case: &Case, info: &[RegionInfo]) -> Result<Union> {
        let rs = &case.regions;
        let lo = |f: fn(&proto::case::Region) -> f64| rs.iter().map(f).fold(f64::MAX, f64::min);
        let hi = |f: fn(&proto::case::Region) -> f64| rs.iter().map(f).fold(f64::MIN, f64::max);
        let x = [lo(|r| r.x[0]), hi(|r| r.x[1])];
        let y = [lo(|r| r.y[0]), hi(|r| r.y[1])];
        // the regions must cover their bounding box
        let n = 200;
        for j in 0..n {
            for i in 0..n {
                let p = [
                    x[0] + (i as f64 + 0.5) / n as f64 * (x[1] - x[0]),
                    y[0] + (j as f64 + 0.5) / n as f64 * (y[1] - y[0]),
                ];
                if !rs.iter().any(|r| r.contains(p)) {
                    return Err(invalid(case, format!(
                        "the regions do not cover their bounding box [{}, {}]×[{}, {}] (no region holds ({:.3}, {:.3})); a warm start needs a rectangular union: set schedule.warm_start = false",
                        x[0], x[1], y[0], y[1], p[0], p[1]
                    )));
                }
            }
        }
        let tol = 1e-9 * (x[1] - x[0]).max(y[1] - y[0]);
        let on_box = |r: &proto::case::Region, s: Side| match s {
            Side::Left => (r.x[0] - x[0]).abs() < tol,
            Side::Right => (r.x[1] - x[1]).abs() < tol,
            Side::Bottom => (r.y[0] - y[0]).abs() < tol,
            Side::Top => (r.y[1] - y[1]).abs() < tol,
        };
        let mut sides = Vec::new();
        for s in Side::ALL {
            let mut found: Option<(&str, &Boundary)> = None;
            for r in rs.iter().filter(|r| on_box(r, s)) {
                let b = r.side(s);
                if !matches!(b, Boundary::Periodic | Boundary::Wall { .. }) {
                    return Err(invalid(case, format!(
                        "region `{}`'s {} side lies on the union's boundary but is {}; a warm start takes only walls and periodic sides there",
                        r.name,
                        s.name(),
                        kind_name(b)
                    )));
                }
                match found {
                    Some((other, fb)) if fb != b => {
                        return Err(invalid(case, format!(
                            "the {} side of the union is {} in region `{other}` but {} in `{}`; a warm start needs one condition per side",
                            s.name(),
                            describe(fb),
                            describe(b),
                            r.name
                        )))
                    }
                    Some(_) => {}
                    None => found = Some((&r.name, b)),
                }
            }
            let (_, b) = found
                .ok_or_else(|| invalid(case, format!("no region lies on the {} side", s.name())))?;
            sides.push(b.clone());
        }
        let body_force = rs[0].body_force;
        if let Some(r) = rs.iter().find(|r| r.body_force != body_force) {
            return Err(invalid(
                case,
                format!(
                    "regions `{}` and `{}` have different body forces; a warm start needs one",
                    rs[0].name, r.name
                ),
            ));
        }
        let ns: Vec<(&proto::case::Region, &RegionInfo)> = rs
            .iter()
            .zip(info)
            .filter(|(r, _)| r.solver == SolverKind::Ns)
            .collect();
        let &(first, first_info) = ns.first().ok_or_else(|| {
            invalid(
                case,
                "a warm start takes its viscosity from an ns region, and the case has none",
            )
        })?;
        let ru = first.units.unwrap_or(case.units);
        let nu = first_info.nu.unwrap_or(0.0) * case.units.nu / ru.nu;
        // the finest NS spacing along each axis, in case units
        let fine = |f: &dyn Fn(&proto::case::Region, [usize; 2]) -> f64| {
            ns.iter()
                .filter_map(|(r, i)| Some(f(r, i.grid?)))
                .fold(f64::MAX, f64::min)
        };
        let hx = fine(&|r, [nx, _]| (r.x[1] - r.x[0]) / nx as f64);
        let hy = fine(&|r, [_, ny]| (r.y[1] - r.y[0]) / ny as f64);
        let cells = |w: f64, h: f64| ((w / h).round() as usize).clamp(4, MAX_CELLS);
        let (nx, ny) = (cells(x[1] - x[0], hx), cells(y[1] - y[0], hy));
        let hmin = ((x[1] - x[0]) / nx as f64).min((y[1] - y[0]) / ny as f64);
        let v = case.velocity_scale.abs().max(f64::MIN_POSITIVE);
        let dt = COURANT * hmin / v;
        // τ: a tenth of the slowest viscous time L²/(π²ν) of the largest walled extent L
        let walled =
            |a: Side, w: f64| (!matches!(sides[a.index()], Boundary::Periodic)).then_some(w);
        let l = [
            walled(Side::Left, x[1] - x[0]),
            walled(Side::Bottom, y[1] - y[0]),
        ]
        .into_iter()
        .flatten()
        .fold(0.0f64, f64::max)
        .max(hmin);
        let relax = l * l / (std::f64::consts::PI.powi(2) * nu.max(f64::MIN_POSITIVE));
        let steps = ((0.1 * relax) / dt).ceil().max(1.0);
        let sides: [Boundary; 4] = sides
            .try_into()
            .map_err(|_| invalid(case, "four sides expected"))?;
        Ok(Union {
            x,
            y,
            sides,
            body_force,
            nu,
            nx,
            ny,
            dt,
            tau: steps * dt,
        })
    }

    /// The warm-start case file: one NS region, two cuts for the steady-state test, the field
    /// map on the grid's cell centres.
    fn case_toml(&self, case: &Case) -> String {
        let side = |b: &Boundary| match b {
            Boundary::Wall { velocity } => format!(
                "{{ kind = \"wall\", velocity = [{:e}, {:e}] }}",
                velocity[0], velocity[1]
            ),
            _ => "{ kind = \"periodic\" }".to_string(),
        };
        let [x0, x1] = self.x;
        let [y0, y1] = self.y;
        let (xm, ym) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Warm start of `{}` (schedule.warm_start): NS over the union of its regions, written by the coupler.",
            case.name
        );
        let _ = writeln!(s, "version = {CASE_VERSION}");
        let _ = writeln!(s, "name = \"{}-warm-start\"", case.name);
        let _ = writeln!(s, "velocity_scale = {:e}", case.velocity_scale);
        let _ = writeln!(
            s,
            "units = {{ length = {:e}, nu = {:e} }}",
            case.units.length, case.units.nu
        );
        let _ = writeln!(s, "\n[schedule]\nmode = \"sequential\"\norder = [\"warm\"]");
        let _ = writeln!(
            s,
            "timeout_s = {:e}\nstartup_timeout_s = {:e}",
            case.schedule.timeout_s, case.schedule.startup_timeout_s
        );
        let _ = writeln!(
            s,
            "\n[[phase]]\nname = \"steady\"\ntau = {:e}\nmax_iterations = {MAX_ITERATIONS}\ntolerance = {TOLERANCE:e}\nwindow = 3",
            self.tau
        );
        let _ = writeln!(
            s,
            "\n[[region]]\nname = \"warm\"\nsolver = \"ns\"\ndt = {:e}\nx = [{x0:e}, {x1:e}]\ny = [{y0:e}, {y1:e}]\nnu = {:e}",
            self.dt, self.nu
        );
        let _ = writeln!(
            s,
            "body_force = [{:e}, {:e}]",
            self.body_force[0], self.body_force[1]
        );
        for (sd, b) in Side::ALL.iter().zip(&self.sides) {
            let _ = writeln!(s, "{} = {}", sd.name(), side(b));
        }
        let _ = writeln!(s, "ns = {{ nx = {}, ny = {} }}", self.nx, self.ny);
        let _ = writeln!(
            s,
            "\n[[cut]]\nname = \"mid_x\"\nfrom = [{xm:e}, {y0:e}]\nto = [{xm:e}, {y1:e}]\npoints = 51"
        );
        let _ = writeln!(
            s,
            "\n[[cut]]\nname = \"mid_y\"\nfrom = [{x0:e}, {ym:e}]\nto = [{x1:e}, {ym:e}]\npoints = 51"
        );
        let _ = writeln!(
            s,
            "\n[[map]]\nname = \"field\"\nx = [{x0:e}, {x1:e}]\ny = [{y0:e}, {y1:e}]\nnx = {}\nny = {}",
            self.nx, self.ny
        );
        s
    }

    /// The field file: the map's cell centres plus the union's edges, where a wall gives its
    /// velocity and a periodic side the mean across the seam (corners: the mean of their two
    /// edges).
    fn field_csv(&self, map: &crate::output::MapResult) -> Result<String> {
        let (nx, ny) = (map.nx, map.ny);
        let mut u = vec![[0.0; 2]; nx * ny];
        for (k, (a, b)) in map.u.iter().zip(&map.v).enumerate() {
            match (a, b) {
                (Some(a), Some(b)) if a.is_finite() && b.is_finite() => u[k] = [*a, *b],
                _ => {
                    return Err(bad(format!(
                        "the warm-start field has no finite value at ({}, {})",
                        map.points[k][0], map.points[k][1]
                    )))
                }
            }
        }
        let c = |i: usize, j: usize| u[j * nx + i];
        let mean = |a: [f64; 2], b: [f64; 2]| [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let wall = |s: Side| match &self.sides[s.index()] {
            Boundary::Wall { velocity } => Some(*velocity),
            _ => None,
        };
        let mut xs = vec![self.x[0]];
        xs.extend((0..nx).map(|i| map.points[i][0]));
        xs.push(self.x[1]);
        let mut ys = vec![self.y[0]];
        ys.extend((0..ny).map(|j| map.points[j * nx][1]));
        ys.push(self.y[1]);
        // value at extended index (i, j), 0 and n+1 being the edges
        let edge_x = |j: usize, s: Side| wall(s).unwrap_or_else(|| mean(c(0, j), c(nx - 1, j)));
        let edge_y = |i: usize, s: Side| wall(s).unwrap_or_else(|| mean(c(i, 0), c(i, ny - 1)));
        let value = |i: usize, j: usize| -> [f64; 2] {
            let (ei, ej) = (i == 0 || i == nx + 1, j == 0 || j == ny + 1);
            let sx = if i == 0 { Side::Left } else { Side::Right };
            let sy = if j == 0 { Side::Bottom } else { Side::Top };
            match (ei, ej) {
                (false, false) => c(i - 1, j - 1),
                (true, false) => edge_x(j - 1, sx),
                (false, true) => edge_y(i - 1, sy),
                (true, true) => {
                    let ci = if i == 0 { 0 } else { nx - 1 };
                    let cj = if j == 0 { 0 } else { ny - 1 };
                    mean(edge_x(cj, sx), edge_y(ci, sy))
                }
            }
        };
        let mut pts = Vec::new();
        let (mut us, mut vs) = (Vec::new(), Vec::new());
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let w = value(i, j);
                pts.push([x, y]);
                us.push(w[0]);
                vs.push(w[1]);
            }
        }
        Ok(VelocityField::to_csv(&pts, &us, &vs))
    }
}

fn kind_name(b: &Boundary) -> &'static str {
    match b {
        Boundary::Periodic => "periodic",
        Boundary::Wall { .. } => "a wall",
        Boundary::Coupled { .. } => "coupled",
        Boundary::Interface { .. } => "an interface",
    }
}

fn describe(b: &Boundary) -> String {
    match b {
        Boundary::Wall { velocity } => {
            format!("a wall moving at ({}, {})", velocity[0], velocity[1])
        }
        other => kind_name(other).to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cavity() -> Case {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/cavity-re50.toml");
        Case::load(&p).expect("cases/cavity-re50.toml loads")
    }

    /// What the solvers of the cavity say of their regions: the NS region's grid and ν as
    /// `ns-solver validate` reports them (100 × 60 cells, ν = 0.576 of the case file).
    fn info(c: &Case) -> Vec<RegionInfo> {
        c.regions
            .iter()
            .map(|r| match r.solver.known() {
                Some(SolverKind::Ns) => RegionInfo {
                    nu: Some(0.576),
                    grid: Some([100, 60]),
                    ..RegionInfo::default()
                },
                _ => RegionInfo::default(),
            })
            .collect()
    }

    #[test]
    fn the_cavity_union_is_the_whole_cavity_with_its_lid() {
        let u = Union::of(&cavity(), &info(&cavity())).expect("a rectangle");
        assert_eq!((u.x, u.y), ([0.0, 50.0], [0.0, 50.0]));
        assert_eq!((u.nx, u.ny), (100, 100), "the NS region's spacing 0.5");
        assert_eq!(
            u.sides[Side::Top.index()],
            Boundary::Wall {
                velocity: [0.576, 0.0]
            }
        );
        assert_eq!(
            u.sides[Side::Left.index()],
            Boundary::Wall {
                velocity: [0.0, 0.0]
            }
        );
        assert!((u.nu - 0.576).abs() < 1e-15);
        // CFL 0.4 on h = 0.5 at V = 0.576; τ an integer number of steps
        assert!((u.dt - 0.4 * 0.5 / 0.576).abs() < 1e-12);
        let steps = u.tau / u.dt;
        assert!((steps - steps.round()).abs() < 1e-9 && steps >= 1.0);
    }

    #[test]
    fn a_hole_in_the_union_is_refused_with_what_to_do() {
        let mut c = cavity();
        c.regions[0].x = [0.0, 25.0]; // MD: [25, 50]×[45, 50] is left uncovered
        let e = Union::of(&c, &info(&c)).err().expect("refused").to_string();
        assert!(e.contains("do not cover their bounding box"), "{e}");
        assert!(e.contains("schedule.warm_start = false"), "{e}");
    }

    #[test]
    fn regions_that_disagree_on_a_side_of_the_union_are_refused() {
        let mut c = cavity();
        c.regions[0].left = Boundary::Wall {
            velocity: [0.0, 0.1],
        };
        let e = Union::of(&c, &info(&c)).err().expect("refused").to_string();
        assert!(
            e.contains("left side of the union") && e.contains("`md`"),
            "{e}"
        );
    }

    #[test]
    fn the_field_file_holds_the_centres_and_the_walls() {
        let u = Union::of(&cavity(), &info(&cavity())).expect("a rectangle");
        let map = crate::output::MapResult {
            name: "field".into(),
            nx: 2,
            ny: 2,
            extent: [[0.0, 50.0], [0.0, 50.0]],
            points: vec![[12.5, 12.5], [37.5, 12.5], [12.5, 37.5], [37.5, 37.5]],
            u: vec![Some(0.1), Some(0.2), Some(0.3), Some(0.4)],
            v: vec![Some(0.0); 4],
            density: vec![None; 4],
            region: vec![Some(2); 4],
        };
        let f = VelocityField::parse(&u.field_csv(&map).expect("finite")).expect("parses");
        assert!((f.at(12.5, 37.5)[0] - 0.3).abs() < 1e-12, "a centre");
        assert!((f.at(25.0, 50.0)[0] - 0.576).abs() < 1e-12, "the lid");
        assert!(f.at(0.0, 25.0)[0].abs() < 1e-12, "the left wall");
        // the lid corner: the mean of the lid and the side wall
        assert!((f.at(50.0, 50.0)[0] - 0.288).abs() < 1e-12);
    }
}
