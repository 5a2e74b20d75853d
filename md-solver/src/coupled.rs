//! The MD region in a coupled run (USHER insertion at coupled faces): `md-solver --case CASE --region NAME --run-id ID`.

use crate::lennard_jones::{LjForce, MdFluid};
use crate::region::{MdRegion, MdRegionSpec};
use particles::coupled::{box_and_faces, CoupledError, CoupledParticles};
use particles::BodyForce;
use proto::SolverContext;

/// Build the MD region of a case: the fluid preset, the box and faces from the region's sides,
/// a uniform body force (case acceleration mapped to region units).
pub fn build(ctx: &SolverContext) -> Result<CoupledParticles<LjForce>, CoupledError> {
    let r = ctx.region;
    let setup = |reason: String| CoupledError::Setup {
        region: r.name.clone(),
        reason,
    };
    let p = r
        .particles
        .as_ref()
        .ok_or_else(|| setup("no [region.particles] section".into()))?;
    let fluid = MdFluid::preset(&p.fluid).ok_or_else(|| {
        setup(format!(
            "particles.fluid = `{}` is not an MD preset (table1, table2)",
            p.fluid
        ))
    })?;
    let mut fluid = fluid;
    if let Some(fp) = &p.params {
        if let Some(g) = fp.gamma {
            fluid.gamma = g;
            fluid.sigma = (2.0 * g * fluid.kbt).sqrt();
        }
        if let Some(e) = fp.epsilon {
            fluid.epsilon = e;
        }
        if let Some(s) = fp.sigma_lj {
            fluid.sigma_lj = s;
        }
        fluid.name = format!("{}-custom", fluid.name);
    }
    let (box_len, faces) = box_and_faces(ctx)?;
    let mut spec = MdRegionSpec::new(fluid.clone(), box_len);
    spec.faces = faces;
    spec.seed = p.seed;
    spec.dt = r.dt;
    spec.threads = p.threads;
    spec.sample_cell = p.sample_cell;
    let mut region = MdRegion::new(spec).map_err(|e| setup(e.to_string()))?;
    let acc = ctx.units.velocity / ctx.units.time();
    if r.body_force != [0.0, 0.0] {
        region.set_body_force(BodyForce::Uniform([
            r.body_force[0] * acc,
            r.body_force[1] * acc,
            0.0,
        ]));
    }
    let model = format!("md-solver {} (Lennard-Jones + DPD thermostat)", fluid.name);
    CoupledParticles::new(ctx, region.sys, model)
}
