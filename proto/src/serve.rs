//! The serve loop every solver binary runs in a coupled run:
//! `<solver> --case CASE.toml --region NAME --run-id ID [--replica K] [--out DIR]
//! [--set KEY=VALUE]...`.
//!
//! It opens the region's channels, builds the solver, reports `Ready`, then applies boundary
//! values and probe definitions and executes commands until `Finish` or `Shutdown`. During long
//! work it sends a heartbeat at least every [`HEARTBEAT`], so that the coupler can tell a busy
//! solver from a hung one. It exits by itself when its parent (the coupler) disappears.

use crate::case::Case;
use crate::channel::SolverEnd;
use crate::error::ProtoError;
use crate::payload::*;
use crate::solver::{Solver, SolverContext};
use crate::units::UnitMap;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Longest quiet period of a working solver.
pub const HEARTBEAT: Duration = Duration::from_millis(400);
/// How long the loop sleeps between checks of its parent when idle.
const IDLE_WAIT: Duration = Duration::from_millis(250);

/// Command-line arguments of a solver in a coupled run.
#[derive(Debug, Clone, clap::Args)]
pub struct SolverArgs {
    /// Case file.
    #[arg(long)]
    pub case: PathBuf,
    /// Region of the case this process runs.
    #[arg(long)]
    pub region: String,
    /// Run id given by the coupler (scopes the channels).
    #[arg(long = "run-id")]
    pub run_id: String,
    /// Which copy of a replicated region this process is (`region.NAME.replicas`; 0 for a
    /// region that is not replicated).
    #[arg(long, default_value_t = 0)]
    pub replica: u32,
    /// Run folder for output files.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Case overrides KEY=VALUE, exactly as given to the coupler (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Exit code when the solver itself failed.
pub const EXIT_SOLVER_ERROR: u8 = 1;
/// Exit code for bad arguments or case.
pub const EXIT_USAGE: u8 = 2;
/// Exit code when the coupler went away.
pub const EXIT_ORPHANED: u8 = 3;

/// The whole `main` of a solver binary `name` that has no commands of its own: `NAME validate
/// --case F --region R` answers with `validate` ([`crate::solver::validate_main`]); anything
/// else is a coupled run, [`SolverArgs`] then [`serve`].
pub fn solver_main<S, F>(
    name: &str,
    validate: impl FnOnce(&Case, usize) -> crate::Result<crate::solver::RegionInfo>,
    build: F,
) -> ExitCode
where
    S: Solver,
    F: FnOnce(&SolverContext) -> Result<S, S::Error>,
{
    use clap::{CommandFactory, FromArgMatches};
    if crate::solver::is_validate_command() {
        return crate::solver::validate_main(name, validate);
    }
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: SolverArgs,
    }
    let m = Cli::command().bin_name(name.to_string()).get_matches();
    match Cli::from_arg_matches(&m) {
        Ok(cli) => serve(&cli.args, build),
        Err(e) => e.exit(),
    }
}

/// Run the serve loop; `build` makes the solver from its context.
pub fn serve<S, F>(args: &SolverArgs, build: F) -> ExitCode
where
    S: Solver,
    F: FnOnce(&SolverContext) -> Result<S, S::Error>,
{
    // the coupler, taken first: a coupler that dies while this process sets up is noticed too
    let parent = std::os::unix::process::parent_id();
    let case = match Case::load_with(&args.case, &args.set) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let Some(region_index) = case.region_index(&args.region) else {
        eprintln!(
            "error: --region {}: no such region in {} (regions: {})",
            args.region,
            args.case.display(),
            case.regions
                .iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        return ExitCode::from(EXIT_USAGE);
    };
    let region = &case.regions[region_index];
    if args.replica >= region.replicas {
        eprintln!(
            "error: --replica {}: region {} has {} replica(s) (region.{}.replicas), so 0 to {}",
            args.replica,
            region.name,
            region.replicas,
            region.name,
            region.replicas.saturating_sub(1)
        );
        return ExitCode::from(EXIT_USAGE);
    }
    let instance = region.instance_name(args.replica);
    let end = match SolverEnd::open(&args.run_id, &instance, case.process_count(), 1024) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("error: region {instance}: cannot open channels: {e}");
            return ExitCode::from(EXIT_SOLVER_ERROR);
        }
    };
    let region_units = region.units_or(case.units);
    let ctx = SolverContext {
        case: &case,
        region,
        region_index,
        units: UnitMap::between(case.units, region_units),
        region_units,
        out_dir: args.out.clone(),
        run_id: &args.run_id,
        replica: args.replica,
        instance,
    };
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<(), String> {
            let mut solver = build(&ctx).map_err(|e| format!("setup failed: {e}"))?;
            run_loop(&end, &mut solver, &ctx, parent)
        }));
    let failure = match result {
        Ok(Ok(())) => None,
        Ok(Err(msg)) => Some(msg),
        Err(panic) => Some(format!(
            "panicked: {}",
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into())
        )),
    };
    match failure {
        None => ExitCode::SUCCESS,
        Some(msg) if msg == ORPHANED => {
            eprintln!("region {}: coupler went away, exiting", ctx.instance);
            ExitCode::from(EXIT_ORPHANED)
        }
        Some(msg) => {
            let text = format!("region {}: {msg}", ctx.instance);
            eprintln!("error: {text}");
            let _ = end.publish_status(Status::new(StatusKind::Error, 0, &text));
            ExitCode::from(EXIT_SOLVER_ERROR)
        }
    }
}

const ORPHANED: &str = "\u{0}orphaned";

fn run_loop<S: Solver>(
    end: &SolverEnd,
    solver: &mut S,
    ctx: &SolverContext,
    parent: u32,
) -> Result<(), String> {
    let ipc = |e: ProtoError| e.to_string();
    let err = |e: S::Error| e.to_string();
    let mut sets: BTreeSet<u32> = BTreeSet::new();
    let mut out = Vec::new();
    let mut compute = Duration::ZERO;
    let mut steps_total: u64 = 0;
    // steps per `advance` call, grown while a call takes under a twentieth of the heartbeat
    let mut chunk = 1u64;
    let mut ready = Status::new(StatusKind::Ready, 0, &solver.describe());
    ready.particles = solver.particles();
    ready.solver = solver.kind().to_u32();
    end.publish_status(ready).map_err(ipc)?;
    // the sides 0..3 and the inner edges of an excluded rectangle (Region::boundary_indices)
    let boundaries = ctx.region.boundary_indices();
    loop {
        end.wait(IDLE_WAIT).map_err(ipc)?;
        if std::os::unix::process::parent_id() != parent {
            return Err(ORPHANED.into());
        }
        drain_bc(end, solver, &mut sets, ctx.region_index, &boundaries)?;
        while let Some(cmd) = end.next_command().map_err(ipc)? {
            // The coupler publishes boundary values before the command they belong to. Drain them
            // again now that the command is here: had the loop woken between the two, they would
            // otherwise be applied one command late, and the run would depend on timing.
            drain_bc(end, solver, &mut sets, ctx.region_index, &boundaries)?;
            let kind = CommandKind::try_from(cmd.kind)
                .map_err(|e| format!("{e} in a command from the coupler (seq {})", cmd.seq))?;
            match kind {
                CommandKind::Advance | CommandKind::Sample => {
                    let t0 = Instant::now();
                    if kind == CommandKind::Advance {
                        let expect = cmd.steps as f64 * solver.dt();
                        if (expect - cmd.tau).abs() > 1e-9 * cmd.tau.abs().max(1.0) {
                            return Err(format!(
                                "advance of {} steps × dt {} = {expect} does not match tau {}",
                                cmd.steps,
                                solver.dt(),
                                cmd.tau
                            ));
                        }
                        if cmd.flags & FLAG_ACCUMULATE == 0 {
                            solver.begin_window();
                        }
                        let mut beat = Instant::now();
                        let mut left = cmd.steps;
                        while left > 0 {
                            let n = chunk.min(left);
                            let c0 = Instant::now();
                            solver.advance(n).map_err(err)?;
                            steps_total += n;
                            left -= n;
                            // chunks of at most about a tenth of the heartbeat period
                            if c0.elapsed() < HEARTBEAT / 20 {
                                chunk = (2 * chunk).min(1 << 20);
                            } else if c0.elapsed() > HEARTBEAT / 10 && chunk > 1 {
                                chunk /= 2;
                            }
                            if beat.elapsed() >= HEARTBEAT {
                                beat = Instant::now();
                                let mut s = Status::new(StatusKind::Heartbeat, cmd.seq, "");
                                s.steps = steps_total;
                                end.publish_status(s).map_err(ipc)?;
                                if std::os::unix::process::parent_id() != parent {
                                    return Err(ORPHANED.into());
                                }
                            }
                        }
                    }
                    for &set in &sets {
                        solver.sample(set, &mut out).map_err(err)?;
                        let header = SampleHeader {
                            run: 0,
                            seq: cmd.seq,
                            iteration: cmd.iteration,
                            set,
                            len: out.len() as u32,
                            time: solver.time(),
                            window_steps: solver.window_steps(),
                        };
                        end.publish_samples(header, &out).map_err(ipc)?;
                    }
                    compute += t0.elapsed();
                    let mut s = Status::new(StatusKind::Done, cmd.seq, "");
                    s.steps = steps_total;
                    s.particles = solver.particles();
                    s.compute_s = compute.as_secs_f64();
                    s.flux_correction = solver.flux_correction();
                    if let Some(h) = solver.health() {
                        s.health = h;
                    }
                    end.publish_status(s).map_err(ipc)?;
                }
                CommandKind::Finish => {
                    if let Some(dir) = &ctx.out_dir {
                        solver.write_output(dir).map_err(err)?;
                    }
                    let mut s = Status::new(StatusKind::Finished, cmd.seq, "");
                    s.steps = steps_total;
                    s.particles = solver.particles();
                    s.compute_s = compute.as_secs_f64();
                    end.publish_status(s).map_err(ipc)?;
                    return Ok(());
                }
                CommandKind::Shutdown => return Ok(()),
                CommandKind::Checkpoint | CommandKind::Restore => {
                    let mut c = crate::checkpoint::Counters {
                        steps: steps_total,
                        compute,
                    };
                    crate::checkpoint::serve_command(solver, ctx, kind, cmd.iteration, &mut c)?;
                    (steps_total, compute) = (c.steps, c.compute);
                    let mut s = Status::new(StatusKind::Done, cmd.seq, "");
                    s.steps = steps_total;
                    s.particles = solver.particles();
                    s.compute_s = compute.as_secs_f64();
                    s.flux_correction = solver.flux_correction();
                    end.publish_status(s).map_err(ipc)?;
                }
            }
        }
    }
}

/// Apply every waiting bc message: boundary values, probe definitions, interface stresses.
/// A message for another region, with a length its records do not have, or for a side that
/// does not exist, is a protocol error naming the field; it is not applied.
fn drain_bc<S: Solver>(
    end: &SolverEnd,
    solver: &mut S,
    sets: &mut BTreeSet<u32>,
    region: usize,
    boundaries: &[usize],
) -> Result<(), String> {
    let ipc = |e: ProtoError| e.to_string();
    let err = |e: S::Error| e.to_string();
    while let Some(msg) = end.next_bc().map_err(ipc)? {
        let h = msg.header;
        let bad = |field: &str, got: u32, want: String| {
            format!("protocol violation: bc message with field `{field}` = {got}, expected {want}; not applied")
        };
        if h.region as usize != region {
            return Err(bad("region", h.region, format!("{region} (this region)")));
        }
        if h.len as usize != msg.records.len() {
            return Err(bad(
                "len",
                h.len,
                format!("{} (the records it carries)", msg.records.len()),
            ));
        }
        let kind = BcKind::try_from(h.kind)
            .map_err(|e| format!("{e} in a bc message from the coupler; not applied"))?;
        let side_kind = matches!(kind, BcKind::Values | BcKind::Stress);
        if side_kind && !boundaries.contains(&(h.index as usize)) {
            return Err(bad(
                "index",
                h.index,
                format!("a boundary of this region {boundaries:?}"),
            ));
        }
        match kind {
            BcKind::Values => {
                solver
                    .set_boundary(h.index as usize, &msg.records)
                    .map_err(err)?;
            }
            BcKind::Probes => {
                let pts: Vec<[f64; 2]> = msg.records.iter().map(|r| [r.x, r.y]).collect();
                solver.define_probes(h.index, &pts).map_err(err)?;
                sets.insert(h.index);
            }
            BcKind::Stress => match solver.set_interface_stress(h.index as usize, &msg.records) {
                Some(r) => r.map_err(err)?,
                None => {
                    return Err(format!(
                        "{} has no zero-overlap interface support (side {})",
                        solver.describe(),
                        h.index
                    ))
                }
            },
        }
    }
    Ok(())
}
