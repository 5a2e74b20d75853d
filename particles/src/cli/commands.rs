//! Running the standalone subcommands and printing their results (text, or JSON with
//! `--json`).

use super::{bench, measure_eos, measure_viscosity, CliError, ParticleFluid, SolverCli};
use super::{BenchArgs, Cmd, DescribeArgs, EosArgs, PressureForceArgs, ViscosityArgs};
use crate::eos::EosParams;
use crate::pressure_force::PressureTable;
use crate::viscosity::ViscosityParams;
use serde::Serialize;

/// Run one subcommand.
pub fn run<C: SolverCli>(cmd: Cmd<C>) -> Result<(), CliError> {
    match cmd {
        Cmd::Viscosity(a) => viscosity(a),
        Cmd::PressureForce(a) => pressure_force(a),
        Cmd::Bench(a) => bench_cmd(a),
        Cmd::Describe(a) => describe(a),
        Cmd::Eos(a) => eos(a),
    }
}

use proto::solver::FluidState;

fn describe<C: SolverCli>(a: DescribeArgs<C>) -> Result<(), CliError> {
    let mut fluid = a.common.fluid()?;
    let name = fluid.name().to_string();
    let sound_speed = fluid.sound_speed();
    let s = fluid.shared_mut();
    let state = FluidState {
        fluid: name,
        density: *s.density,
        kbt: *s.kbt,
        mass: 1.0,
        sound_speed,
    };
    if a.common.json {
        return print_json(&state);
    }
    let c = state
        .sound_speed
        .map_or("not measured (see `eos`)".to_string(), |c| c.to_string());
    println!(
        "{}: n = {}, k_B T = {}, m = {}, c_T = {c}",
        state.fluid, state.density, state.kbt, state.mass
    );
    Ok(())
}

fn print_json<T: Serialize>(v: &T) -> Result<(), CliError> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

fn viscosity<C: SolverCli>(a: ViscosityArgs<C>) -> Result<(), CliError> {
    let c = &a.common;
    let fluid = c.fluid()?;
    let d = C::viscosity_defaults(&fluid);
    let blocks = a.blocks.unwrap_or(d.blocks);
    if blocks < 2 {
        return Err(CliError::OutOfRange {
            flag: "--blocks",
            expected: ">= 2",
            value: blocks.to_string(),
        });
    }
    let vp = ViscosityParams {
        box_len: a.box_len.unwrap_or(d.box_len),
        g: a.g.unwrap_or(d.g),
        equil_steps: a.equil.unwrap_or(d.equil_steps),
        steps: a.steps.unwrap_or(d.steps),
        blocks,
        skip: a.skip.unwrap_or(d.skip),
        nu_guess: C::nu_guess(&fluid, &a.solver).unwrap_or(d.nu_guess),
        seed: c.seed,
        dt: c.dt,
        threads: c.threads,
        ..d
    };
    // the fit needs three bins (of 0.5) in each half between the cut-out layers
    if !(vp.skip >= 0.0 && vp.box_len[1] / 2.0 - 2.0 * vp.skip >= 3.0 * vp.bin) {
        return Err(CliError::OutOfRange {
            flag: "--skip",
            expected: ">= 0 and <= (L_y / 2 - 1.5) / 2 (three bins of 0.5 left in each half; \
                       or a larger --box L_y)",
            value: vp.skip.to_string(),
        });
    }
    let r = measure_viscosity(fluid, &vp).map_err(|e| CliError::run("viscosity", e))?;
    for w in &r.warnings {
        eprintln!("{}: warning: {w}", C::NAME);
    }
    if c.json {
        return print_json(&r);
    }
    println!(
        "fluid {}: nu = {:.4} +- {:.4} ({} blocks, lag-1 {:.2}{}; halves {:.4}, {:.4}; first/second \
         half of the run {:.4}, {:.4}); kBT = {:.4}; pressure = {:.3}; u_max = {:.3}; {} particles, \
         {} steps, {:.1} s",
        r.fluid,
        r.nu,
        r.nu_err,
        r.nu_blocks.len(),
        r.block_lag1,
        if r.warnings.is_empty() {
            ""
        } else {
            ", NOT TRUSTED: see the warnings"
        },
        r.nu_halves[0],
        r.nu_halves[1],
        r.nu_time_halves[0],
        r.nu_time_halves[1],
        r.temperature,
        r.pressure,
        r.u_max,
        r.particles,
        r.steps,
        r.wall_s
    );
    Ok(())
}

fn pressure_force<C: SolverCli>(a: PressureForceArgs<C>) -> Result<(), CliError> {
    let c = &a.common;
    let fluid = c.fluid()?;
    let dir = a
        .cache_dir
        .clone()
        .unwrap_or_else(PressureTable::default_cache_dir);
    let path = fluid.pressure_table_path(&dir, c.dt);
    if a.recompute {
        let _ = std::fs::remove_file(&path);
    }
    let (t, cached) = fluid
        .pressure_table(c.dt, c.seed, c.threads, dir)
        .map_err(|e| CliError::run("pressure-force", e))?;
    if c.json {
        return print_json(&serde_json::json!({
            "fluid": fluid.name(), "cached": cached, "path": path, "table": t
        }));
    }
    println!(
        "# F_p(h) for {} ({}; {} samples) {}",
        fluid.name(),
        if cached { "from cache" } else { "tabulated" },
        t.samples,
        path.display()
    );
    println!("# h  F_p  err");
    for k in 0..t.h.len() {
        println!("{:.3} {:.4} {:.4}", t.h[k], t.f[k], t.err[k]);
    }
    Ok(())
}

fn bench_cmd<C: SolverCli>(a: BenchArgs<C>) -> Result<(), CliError> {
    let c = &a.common;
    let fluid = c.fluid()?;
    let r = bench(fluid, a.box_len, a.steps, a.warmup, c.threads, c.seed, c.dt)
        .map_err(|e| CliError::run("bench", e))?;
    if c.json {
        return print_json(&r);
    }
    println!(
        "{} particles, {} steps, {} threads ({} kernel): {:.2} s, {:.3e} particle-steps/s, {:.0} B/particle, kBT {:.3}",
        r.particles,
        r.steps,
        r.threads,
        r.kernel,
        r.wall_s,
        r.particle_steps_per_s,
        r.bytes_per_particle,
        r.temperature
    );
    let stages: Vec<String> = r
        .stages
        .iter()
        .map(|(k, v)| format!("{k} {:.3}", v.as_f64().unwrap_or(0.0)))
        .collect();
    println!("  wall s per stage: {}", stages.join(", "));
    Ok(())
}

fn eos<C: SolverCli>(a: EosArgs<C>) -> Result<(), CliError> {
    let c = &a.common;
    let fluid = c.fluid()?;
    if !(a.step > 0.0 && a.step < 0.5) {
        return Err(CliError::OutOfRange {
            flag: "--step",
            expected: "in (0, 0.5)",
            value: a.step.to_string(),
        });
    }
    if a.steps < 200 {
        return Err(CliError::OutOfRange {
            flag: "--steps",
            expected: ">= 200 (20 blocks of pressure samples every 10 steps)",
            value: a.steps.to_string(),
        });
    }
    let p = EosParams {
        box_len: a.box_len,
        step: a.step,
        equil_steps: a.equil,
        steps: a.steps,
        seed: c.seed,
        dt: c.dt,
        threads: c.threads,
        ..EosParams::default()
    };
    let r = measure_eos(fluid, &p).map_err(|e| CliError::run("eos", e))?;
    if c.json {
        return print_json(&r);
    }
    for q in &r.points {
        println!(
            "n = {:.4}: P = {:.4} +- {:.4}, kBT = {:.4} ({} particles)",
            q.density, q.pressure, q.pressure_err, q.temperature, q.particles
        );
    }
    println!(
        "fluid {}: dP/dn = {:.4} +- {:.4}, c_T = {:.4} +- {:.4}, kappa_T = {:.4}; {} steps per density, {:.1} s",
        r.fluid,
        r.dp_dn,
        r.dp_dn_err,
        r.sound_speed,
        r.sound_speed_err,
        r.compressibility,
        r.steps,
        r.wall_s
    );
    Ok(())
}
