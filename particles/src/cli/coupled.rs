//! The particle region of a coupled run (`<solver> --case CASE --region NAME --run-id ID`),
//! built from its case section for any [`ParticleFluid`].

use super::{ParticleFluid, SystemSetup};
use crate::body_force::BodyForce;
use crate::coupled::{box_and_faces, CoupledError, CoupledParticles};
use proto::SolverContext;

/// Build the region: the fluid preset with the case's parameter changes, the box and faces from
/// the region's sides, a uniform body force (case acceleration mapped to region units).
pub fn build<F: ParticleFluid>(
    ctx: &SolverContext,
) -> Result<CoupledParticles<F::Force>, CoupledError> {
    let r = ctx.region;
    let setup = |reason: String| CoupledError::Setup {
        region: r.name.clone(),
        reason,
    };
    let p = crate::coupled::params(ctx)?;
    let fluid = F::from_case(&p).map_err(setup)?;
    let (box_len, faces) = box_and_faces(ctx)?;
    let spec = SystemSetup {
        box_len,
        faces,
        seed: p.seed,
        dt: r.dt,
        threads: p.threads,
    };
    let mut sys = fluid
        .build_system(&spec)
        .map_err(|e| setup(e.to_string()))?;
    let acc = ctx.units.velocity / ctx.units.time();
    if r.body_force != [0.0, 0.0] {
        sys.set_body_force(BodyForce::Uniform([
            r.body_force[0] * acc,
            r.body_force[1] * acc,
            0.0,
        ]));
    }
    let field = proto::initial_field::for_region(ctx.case, r).map_err(|e| setup(e.to_string()))?;
    // box frame (region units) → case position; case velocity → region velocity
    let (l, v, o) = (ctx.units.length, ctx.units.velocity, [r.x[0], r.y[0]]);
    let flow = |f: &proto::initial_field::VelocityField, x: f64, y: f64| {
        let [a, b] = f.at(o[0] + x / l, o[1] + y / l);
        [a * v, b * v]
    };
    if let Some(f) = &field {
        crate::initial_flow::add_flow(&mut sys.p, |x, y| flow(f, x, y));
    }
    let mut region = CoupledParticles::new(ctx, sys, fluid.model(), F::SOLVER)?;
    if let (Some(f), Some(nu)) = (&field, r.initial.as_ref().and_then(|i| i.nu)) {
        // ν: case units → region units (length² / time = length × velocity)
        region.start_boundary_forces(|x, y| flow(f, x, y), nu * l * v);
    }
    Ok(region)
}
