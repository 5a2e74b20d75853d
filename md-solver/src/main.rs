//! `md-solver`: standalone MD calibration and benchmark runs.

use clap::{Args, Parser, Subcommand};
use md_solver::{bench, measure_viscosity, pressure_table, MdFluid, ViscosityParams};
use particles::PressureTable;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "md-solver",
    version,
    about = "MD region of the triple-decker MD-DPD-NS simulator"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Measure the kinematic viscosity by the periodic reverse-Poiseuille method.
    Viscosity {
        #[command(flatten)]
        common: Common,
        /// Box edges Lx,Ly,Lz (Ly is split into the two flow halves).
        #[arg(long = "box", value_parser = parse_box, default_value = "10,12,6")]
        box_len: [f64; 3],
        /// Body force magnitude g.
        #[arg(long, default_value_t = 0.1)]
        g: f64,
        /// Equilibration steps.
        #[arg(long, default_value_t = 4000)]
        equil: usize,
        /// Production steps.
        #[arg(long, default_value_t = 24000)]
        steps: usize,
        /// Blocks for the error estimate.
        #[arg(long, default_value_t = 8)]
        blocks: usize,
        /// Viscosity guess for the initial profile (default: 0.58 for table1, 2.4 for table2).
        #[arg(long)]
        nu_guess: Option<f64>,
    },
    /// Tabulate (or load from cache) the boundary pressure force F_p(h).
    PressureForce {
        #[command(flatten)]
        common: Common,
        /// Cache directory (default: $TD_CACHE_DIR, $XDG_CACHE_HOME/triple-decker, ~/.cache/triple-decker).
        #[arg(long)]
        cache_dir: Option<PathBuf>,
        /// Recompute even if a cached table exists.
        #[arg(long)]
        recompute: bool,
    },
    /// Throughput of a periodic box at the fluid's density.
    Bench {
        #[command(flatten)]
        common: Common,
        #[arg(long = "box", value_parser = parse_box, default_value = "50,25,10")]
        box_len: [f64; 3],
        #[arg(long, default_value_t = 2000)]
        steps: usize,
        /// Untimed warm-up steps (equilibrates the random start).
        #[arg(long, default_value_t = 200)]
        warmup: usize,
    },
}

#[derive(Args, Debug)]
struct Common {
    /// Fluid preset: table1 (eps=0.3, sigma_MD=0.6, n=3) or table2 (eps=1, sigma_MD=1, n=0.6).
    #[arg(long, default_value = "table1")]
    fluid: String,
    /// Override the LJ energy epsilon.
    #[arg(long)]
    epsilon: Option<f64>,
    /// Override the LJ length sigma_MD.
    #[arg(long)]
    sigma_lj: Option<f64>,
    /// Override the number density n.
    #[arg(long)]
    density: Option<f64>,
    /// Override the cutoff r_c.
    #[arg(long)]
    rc: Option<f64>,
    /// Override gamma (sigma follows from sigma^2 = 2 gamma kBT unless given).
    #[arg(long)]
    gamma: Option<f64>,
    /// Override sigma.
    #[arg(long)]
    sigma: Option<f64>,
    /// Override k_B T.
    #[arg(long)]
    kbt: Option<f64>,
    /// Switch the DPD thermostat off (pure LJ, NVE).
    #[arg(long)]
    no_thermostat: bool,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Time step (paper: 0.005 for Table 1, 0.00375 for Table 2).
    #[arg(long, default_value_t = 0.005)]
    dt: f64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

fn parse_box(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<&str> = s.split(',').collect();
    if v.len() != 3 {
        return Err(format!("expected Lx,Ly,Lz, got '{s}'"));
    }
    let mut out = [0.0; 3];
    for (o, t) in out.iter_mut().zip(v) {
        *o = t
            .trim()
            .parse::<f64>()
            .map_err(|e| format!("bad box edge '{t}': {e}"))?;
        if o.is_nan() || *o <= 0.0 {
            return Err(format!("box edges must be > 0, got {o}"));
        }
    }
    Ok(out)
}

impl Common {
    fn fluid(&self) -> Result<MdFluid, String> {
        let mut f = MdFluid::preset(&self.fluid)
            .ok_or_else(|| format!("unknown fluid '{}' (expected table1 or table2)", self.fluid))?;
        let custom = self.epsilon.is_some()
            || self.sigma_lj.is_some()
            || self.density.is_some()
            || self.rc.is_some()
            || self.gamma.is_some()
            || self.sigma.is_some()
            || self.kbt.is_some()
            || self.no_thermostat;
        if let Some(v) = self.epsilon {
            f.epsilon = v;
        }
        if let Some(v) = self.sigma_lj {
            f.sigma_lj = v;
        }
        if let Some(v) = self.density {
            f.density = v;
        }
        if let Some(v) = self.rc {
            f.rc = v;
        }
        if let Some(v) = self.gamma {
            f.gamma = v;
        }
        if let Some(v) = self.kbt {
            f.kbt = v;
        }
        f.sigma = self.sigma.unwrap_or_else(|| (2.0 * f.gamma * f.kbt).sqrt());
        f.thermostat = !self.no_thermostat;
        if custom {
            f.name = format!("{}-custom", f.name);
        }
        f.validate()?;
        if self.dt.is_nan() || self.dt <= 0.0 || self.dt >= 0.1 {
            return Err(format!("--dt must be in (0, 0.1), got {}", self.dt));
        }
        Ok(f)
    }
}

fn print_json<T: serde::Serialize>(v: &T) {
    println!("{}", serde_json::to_string_pretty(v).expect("serialisable"));
}

fn run(cmd: Cmd) -> Result<(), String> {
    match cmd {
        Cmd::Viscosity {
            common,
            box_len,
            g,
            equil,
            steps,
            blocks,
            nu_guess,
        } => {
            let fluid = common.fluid()?;
            let nu_guess = nu_guess.unwrap_or(if fluid.name.starts_with("table2") {
                2.4
            } else {
                0.58
            });
            if blocks < 2 {
                return Err("--blocks must be >= 2".into());
            }
            let vp = ViscosityParams {
                box_len,
                g,
                equil_steps: equil,
                steps,
                blocks,
                seed: common.seed,
                dt: common.dt,
                threads: common.threads,
                nu_guess,
                ..ViscosityParams::default()
            };
            let r = measure_viscosity(fluid, &vp).map_err(|e| e.to_string())?;
            if r.block_time < 2.0 * r.relax_time {
                eprintln!(
                    "md-solver: warning: blocks of {:.1} time units are shorter than twice the flow \
                     relaxation time {:.1}: nu_err is underestimated (use more --steps or fewer --blocks)",
                    r.block_time, r.relax_time
                );
            }
            if common.json {
                print_json(&r);
            } else {
                println!(
                    "fluid {}: nu = {:.4} +- {:.4} (halves {:.4}, {:.4}); kBT = {:.4}; pressure = {:.3}; \
                     u_max = {:.3}; {} particles, {} steps, {:.1} s",
                    r.fluid,
                    r.nu,
                    r.nu_err,
                    r.nu_halves[0],
                    r.nu_halves[1],
                    r.temperature,
                    r.pressure,
                    r.u_max,
                    r.particles,
                    r.steps,
                    r.wall_s
                );
            }
        }
        Cmd::PressureForce {
            common,
            cache_dir,
            recompute,
        } => {
            let fluid = common.fluid()?;
            let tp = md_solver::region::md_tabulation();
            let dir = cache_dir.unwrap_or_else(PressureTable::default_cache_dir);
            let path = md_solver::region::pressure_table_path(&dir, &fluid, common.dt);
            if recompute {
                let _ = std::fs::remove_file(&path);
            }
            let (t, cached) = pressure_table(
                &fluid,
                common.dt,
                common.seed,
                common.threads,
                Some(dir.clone()),
                &tp,
            )
            .map_err(|e| e.to_string())?;
            if common.json {
                print_json(&serde_json::json!({
                    "fluid": fluid.name, "cached": cached, "path": path, "table": t
                }));
            } else {
                println!(
                    "# F_p(h) for {} ({}; {} samples) {}",
                    fluid.name,
                    if cached { "from cache" } else { "tabulated" },
                    t.samples,
                    path.display()
                );
                println!("# h  F_p  err");
                for k in 0..t.h.len() {
                    println!("{:.3} {:.4} {:.4}", t.h[k], t.f[k], t.err[k]);
                }
            }
        }
        Cmd::Bench {
            common,
            box_len,
            steps,
            warmup,
        } => {
            let fluid = common.fluid()?;
            let r = bench(
                fluid,
                box_len,
                steps,
                warmup,
                common.threads,
                common.seed,
                common.dt,
            )
            .map_err(|e| e.to_string())?;
            if common.json {
                print_json(&r);
            } else {
                println!(
                    "{} particles, {} steps, {} threads: {:.2} s, {:.3e} particle-steps/s, {:.0} B/particle, kBT {:.3}",
                    r.particles,
                    r.steps,
                    r.threads,
                    r.wall_s,
                    r.particle_steps_per_s,
                    r.bytes_per_particle,
                    r.temperature
                );
            }
        }
    }
    Ok(())
}

/// Coupled mode: started by the coupler with `--case`.
#[derive(Parser, Debug)]
#[command(name = "md-solver")]
struct CoupledCli {
    #[command(flatten)]
    args: proto::SolverArgs,
}

fn main() -> ExitCode {
    if std::env::args().any(|a| a == "--case") {
        let cli = CoupledCli::parse();
        return proto::serve(&cli.args, md_solver::coupled::build);
    }
    let cli = Cli::parse();
    let Some(cmd) = cli.cmd else {
        use clap::CommandFactory;
        eprintln!("md-solver: no subcommand given\n");
        let _ = Cli::command().print_help();
        eprintln!();
        return ExitCode::from(2);
    };
    match run(cmd) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("md-solver: error: {e}");
            ExitCode::from(1)
        }
    }
}
