//! The NS region in a coupled run: [`NsSolver`] behind the [`proto::Solver`] trait.

use crate::boundary::{Side, SideKind};
use crate::error::NsError;
use crate::solver::{NsConfig, NsSolver};
use proto::case::{Boundary, INNER_BASE};
use proto::payload::{PointValue, SampleRecord};
use proto::{Solver, SolverContext};
use std::collections::HashMap;
use std::path::Path;

/// An NS region: the solver, its probe sets and its name.
pub struct NsRegion {
    ns: NsSolver,
    name: String,
    probes: HashMap<u32, Vec<[f64; 2]>>,
}

impl NsRegion {
    /// Build the region from its case section. Lengths and velocities of the case are mapped to
    /// the region's units (Eq. 13); the region's `nu` is in its own units.
    pub fn new(ctx: &SolverContext) -> Result<Self, NsError> {
        let r = ctx.region;
        let m = ctx.units;
        let keys = crate::case_keys::ns_keys(ctx.case, ctx.region_index).map_err(|e| {
            NsError::InvalidConfig {
                field: "ns",
                value: r.name.clone(),
                reason: e.to_string(),
            }
        })?;
        let ns = &keys.ns;
        let kinds = Side::ALL.map(|s| match r.side(s) {
            Boundary::Periodic => SideKind::Periodic,
            Boundary::Wall { .. } => SideKind::Wall,
            Boundary::Coupled { .. } => SideKind::Coupled,
            // validation admits interfaces only between particle regions
            Boundary::Interface { .. } => SideKind::Wall,
        });
        // body force is an acceleration: velocity per time
        let acc = m.velocity / m.time();
        let cfg = NsConfig {
            nx: ns.nx,
            ny: ns.ny,
            x: [r.x[0] * m.length, r.x[1] * m.length],
            y: [r.y[0] * m.length, r.y[1] * m.length],
            nu: keys.nu,
            dt: r.dt,
            body_force: [r.body_force[0] * acc, r.body_force[1] * acc],
            sides: kinds,
        };
        let mut solver = NsSolver::new(cfg)?;
        for side in Side::ALL {
            if let Boundary::Wall { velocity } = r.side(side) {
                solver.set_side_uniform(
                    side,
                    velocity[0] * m.velocity,
                    velocity[1] * m.velocity,
                )?;
            }
        }
        if let Some(x) = r.exclude() {
            let kind = match x.boundary {
                Boundary::Coupled { .. } => SideKind::Coupled,
                _ => SideKind::Wall,
            };
            solver.set_excluded(
                [x.x[0] * m.length, x.x[1] * m.length],
                [x.y[0] * m.length, x.y[1] * m.length],
                kind,
            )?;
            if let Boundary::Wall { velocity } = x.boundary {
                for edge in Side::ALL {
                    if solver.excluded().is_some_and(|i| i.has_edge(edge)) {
                        solver.set_inner_uniform(
                            edge,
                            velocity[0] * m.velocity,
                            velocity[1] * m.velocity,
                        )?;
                    }
                }
            }
        }
        if let Some(field) =
            proto::initial_field::for_region(ctx.case, r).map_err(|e| NsError::InvalidConfig {
                field: "initial",
                value: r
                    .initial
                    .as_ref()
                    .map(|f| f.file.clone())
                    .unwrap_or_default(),
                reason: e.to_string(),
            })?
        {
            // grid coordinates are region units; the field is in case units
            solver.set_velocity(|x, y| {
                let [u, v] = field.at(x / m.length, y / m.length);
                [u * m.velocity, v * m.velocity]
            });
        }
        Ok(NsRegion {
            ns: solver,
            name: r.name.clone(),
            probes: HashMap::new(),
        })
    }

    /// The wrapped solver.
    pub fn solver(&self) -> &NsSolver {
        &self.ns
    }
}

impl Solver for NsRegion {
    type Error = NsError;

    fn describe(&self) -> String {
        let c = self.ns.config();
        format!(
            "ns-solver: MAC projection {}×{}, ν = {}, dt = {}",
            c.nx, c.ny, c.nu, c.dt
        )
    }
    fn kind(&self) -> proto::case::SolverKind {
        proto::case::SolverKind::Ns
    }
    fn dt(&self) -> f64 {
        self.ns.config().dt
    }
    fn time(&self) -> f64 {
        self.ns.time()
    }
    fn set_boundary(&mut self, side: usize, values: &[PointValue]) -> Result<(), NsError> {
        let samples: Vec<[f64; 4]> = values.iter().map(|p| [p.x, p.y, p.u, p.v]).collect();
        if let Some(&edge) = side.checked_sub(INNER_BASE).and_then(|e| Side::ALL.get(e)) {
            return self.ns.set_inner_samples(edge, &samples);
        }
        let s = *Side::ALL
            .get(side)
            .ok_or_else(|| NsError::InvalidBoundary {
                side: side.to_string(),
                reason: "boundary index does not exist (0 left, 1 right, 2 bottom, 3 top, 4–7 the \
                     excluded rectangle's left, right, bottom, top edges)"
                    .into(),
            })?;
        self.ns.set_side_samples(s, &samples)
    }
    fn define_probes(&mut self, set: u32, points: &[[f64; 2]]) -> Result<(), NsError> {
        self.probes.insert(set, points.to_vec());
        Ok(())
    }
    fn step(&mut self) -> Result<(), NsError> {
        self.ns.step()
    }
    fn sample(&mut self, set: u32, out: &mut Vec<SampleRecord>) -> Result<(), NsError> {
        out.clear();
        let pts = self
            .probes
            .get(&set)
            .ok_or_else(|| NsError::InvalidConfig {
                field: "probe set",
                value: set.to_string(),
                reason: "the coupler asked for a probe set it never defined".into(),
            })?;
        out.extend(pts.iter().map(|p| {
            let [u, v] = self.ns.velocity_at(p[0], p[1]);
            SampleRecord {
                x: p[0],
                y: p[1],
                u,
                v,
                ..Default::default()
            }
        }));
        Ok(())
    }
    fn save_state(&self, out: &mut dyn std::io::Write) -> Option<Result<(), NsError>> {
        let probes: std::collections::BTreeMap<u32, Vec<[f64; 2]>> =
            self.probes.iter().map(|(k, v)| (*k, v.clone())).collect();
        Some(
            bincode::serialize_into(&mut *out, &probes)
                .map_err(|e| NsError::Checkpoint {
                    reason: e.to_string(),
                })
                .and_then(|()| self.ns.save_state(out)),
        )
    }
    fn restore_state(&mut self, input: &mut dyn std::io::Read) -> Option<Result<(), NsError>> {
        Some((|| {
            let probes: std::collections::BTreeMap<u32, Vec<[f64; 2]>> =
                bincode::deserialize_from(&mut *input).map_err(|e| NsError::Checkpoint {
                    reason: e.to_string(),
                })?;
            self.ns.restore_state(input)?;
            self.probes = probes.into_iter().collect();
            Ok(())
        })())
    }
    fn flux_correction(&self) -> f64 {
        self.ns.last_flux_correction()
    }
    fn write_output(&mut self, dir: &Path) -> Result<(), NsError> {
        let p = dir.join(format!("{}.vtk", self.name));
        self.ns.write_vtk(&p).map_err(|e| NsError::InvalidConfig {
            field: "output",
            value: p.display().to_string(),
            reason: format!("cannot write the VTK file: {e}"),
        })
    }
}
