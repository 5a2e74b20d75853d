//! An analytic Couette region, the smallest solver of the protocol (docs/protocol.md): the steady
//! profile u(y) = u_b + (u_t − u_b)(y − y0)/(y1 − y0), v = 0, between the mean tangential
//! velocities u_b, u_t of its bottom and top sides; no time steps of its own (region units).
//! `couette_region --case F --region R --run-id ID` or `couette_region validate --case F --region
//! R`; its own key `couette = { label = "TEXT" }` (optional) names it in its describe line.

use clap::Parser;
use proto::case::{Boundary, Case, SolverKind};
use proto::payload::{PointValue, SampleRecord};
use proto::{Solver, SolverArgs, SolverContext};
use std::collections::BTreeMap;
use std::process::ExitCode;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: SolverArgs,
}

/// The region: its y extent, the tangential velocity of its bottom and top, its probe sets.
struct Couette {
    y: [f64; 2],
    wall: [f64; 2],
    dt: f64,
    time: f64,
    probes: BTreeMap<u32, Vec<[f64; 2]>>,
    label: String,
}

/// The example's own key `couette.label`, checked as a solver checks its keys.
fn label(case: &Case, i: usize) -> proto::Result<String> {
    let r = &case.regions[i];
    match r.solver_keys.get("couette").map(|t| t.get("label")) {
        None => Ok(String::new()),
        Some(Some(toml::Value::String(l))) => Ok(l.clone()),
        Some(_) => Err(case.invalid(
            format!("region[{i}] ({}).couette.label", r.name),
            "give the label as a string: couette = { label = \"TEXT\" }",
        )),
    }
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
            time: 0.0,
            probes: BTreeMap::new(),
            label: label(ctx.case, ctx.region_index).map_err(|e| e.to_string())?,
        })
    }
}

impl Solver for Couette {
    type Error = String;
    fn describe(&self) -> String {
        let d = format!("couette_region (analytic plane Couette) {}", self.label);
        d.trim_end().into()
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
    if proto::solver::is_validate_command() {
        return proto::solver::validate_main("couette_region", |case, i| {
            let summary = format!("analytic Couette {}", label(case, i)?);
            Ok(proto::solver::RegionInfo {
                summary,
                ..Default::default()
            })
        });
    }
    let cli = Cli::parse();
    proto::serve(&cli.args, Couette::new)
}
