//! An analytic Couette region, the smallest solver of the protocol (docs/protocol.md): the steady
//! profile u(y) = u_b + (u_t − u_b)(y − y0)/(y1 − y0), v = 0, between the mean tangential
//! velocities u_b, u_t of its bottom and top sides (region units). Run as `couette_region
//! [validate] --case F --region R [--run-id ID]`; its own optional key `couette = { label }`.

use proto::case::{Boundary, Case, SolverKind};
use proto::payload::{PointValue, SampleRecord};
use proto::{Solver, SolverContext};
use std::collections::BTreeMap;
use std::process::ExitCode;

/// The region: its y extent, the tangential velocity of its bottom and top, its probe sets.
#[derive(Default)]
struct Couette {
    y: [f64; 2],
    wall: [f64; 2],
    dt: f64,
    time: f64,
    probes: BTreeMap<u32, Vec<[f64; 2]>>,
}

/// The example's own key `couette = { label }`, checked as a solver checks its keys.
#[derive(Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Keys {
    label: String,
}

/// The answer to `validate` (docs/protocol.md §1): a continuum with no grid.
fn describe_region(case: &Case, i: usize) -> proto::Result<proto::solver::RegionInfo> {
    let keys: Keys = case.solver_key(i, "couette")?.unwrap_or_default();
    let summary = format!("analytic Couette {}", keys.label);
    Ok(proto::solver::RegionInfo {
        summary,
        ..Default::default()
    })
}

impl Couette {
    fn new(ctx: &SolverContext) -> Result<Couette, String> {
        let r = ctx.region;
        let side_u = |b: &Boundary| match b {
            Boundary::Wall { velocity } => velocity[0] * ctx.units.velocity,
            _ => 0.0, // coupled: set by the first boundary values
        };
        Ok(Couette {
            y: [r.y[0] * ctx.units.length, r.y[1] * ctx.units.length],
            wall: [side_u(&r.bottom), side_u(&r.top)],
            dt: r.dt,
            ..Couette::default()
        })
    }
}

impl Solver for Couette {
    type Error = String;
    fn describe(&self) -> String {
        "couette_region (analytic plane Couette)".into()
    }
    fn kind(&self) -> SolverKind {
        SolverKind::Ns
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn set_boundary(&mut self, side: usize, values: &[PointValue]) -> Result<(), String> {
        if (side == 2 || side == 3) && !values.is_empty() {
            self.wall[side - 2] = values.iter().map(|p| p.u).sum::<f64>() / values.len() as f64;
        }
        Ok(()) // left and right: the profile does not depend on x
    }
    fn define_probes(&mut self, set: u32, points: &[[f64; 2]]) -> Result<(), String> {
        self.probes.insert(set, points.to_vec());
        Ok(())
    }
    fn step(&mut self) -> Result<(), String> {
        self.time += self.dt;
        Ok(())
    }
    fn sample(&mut self, set: u32, out: &mut Vec<SampleRecord>) -> Result<(), String> {
        let pts = self.probes.get(&set).ok_or(format!("no probe set {set}"))?;
        let ([y0, y1], [ub, ut]) = (self.y, self.wall);
        out.clear();
        out.extend(pts.iter().map(|p| SampleRecord {
            x: p[0],
            y: p[1],
            u: ub + (ut - ub) * (p[1] - y0) / (y1 - y0),
            ..SampleRecord::default()
        }));
        Ok(())
    }
}

fn main() -> ExitCode {
    proto::solver_main("couette_region", describe_region, Couette::new)
}
