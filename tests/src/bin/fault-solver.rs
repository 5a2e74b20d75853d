//! A protocol-speaking stand-in solver for failure tests. Its "model" is trivial (it reports
//! the mean of the boundary values it received); it fails on purpose as `TD_FAULT` says:
//! `exit:N` (exit with code 3 at advance N), `error:N` (report an error), `panic:N`,
//! `hang:N` (stop answering, still alive), `slow:MS` (sleep MS per step), `none`. `TD_FAULT_REGION` limits it to one region.

use clap::Parser;
use proto::payload::{PointValue, SampleRecord};
use proto::{serve, Solver, SolverArgs};
use std::collections::HashMap;
use std::process::ExitCode;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: SolverArgs,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    None,
    Exit(u64),
    Error(u64),
    Panic(u64),
    Hang(u64),
    /// Sleep this many milliseconds per step (a slow but healthy solver).
    Slow(u64),
}

struct Mock {
    dt: f64,
    t: f64,
    steps: u64,
    advances: u64,
    fault: Fault,
    mean: [f64; 2],
    probes: HashMap<u32, Vec<[f64; 2]>>,
    /// Where to note the moment of the fault (`<out>/fault-<region>.time`, unix seconds).
    stamp: Option<std::path::PathBuf>,
}

fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

#[derive(Debug)]
struct MockError(String);
impl std::fmt::Display for MockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Solver for Mock {
    type Error = MockError;
    fn describe(&self) -> String {
        format!("fault-solver ({:?})", self.fault)
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn set_boundary(&mut self, _side: usize, values: &[PointValue]) -> Result<(), MockError> {
        let n = values.len().max(1) as f64;
        self.mean = [
            values.iter().map(|v| v.u).sum::<f64>() / n,
            values.iter().map(|v| v.v).sum::<f64>() / n,
        ];
        Ok(())
    }
    fn define_probes(&mut self, set: u32, points: &[[f64; 2]]) -> Result<(), MockError> {
        self.probes.insert(set, points.to_vec());
        Ok(())
    }
    fn begin_window(&mut self) {
        self.advances += 1;
    }
    fn step(&mut self) -> Result<(), MockError> {
        self.steps += 1;
        self.t += self.dt;
        let due = match self.fault {
            Fault::Exit(n) | Fault::Error(n) | Fault::Panic(n) | Fault::Hang(n) => {
                self.advances >= n
            }
            _ => false,
        };
        if due {
            if let Some(p) = &self.stamp {
                let _ = std::fs::write(p, format!("{}", unix_now()));
            }
        }
        match self.fault {
            Fault::Exit(n) if self.advances >= n => std::process::exit(3),
            Fault::Error(n) if self.advances >= n => {
                return Err(MockError(format!("injected failure at advance {n}")))
            }
            Fault::Panic(n) if self.advances >= n => panic!("injected panic at advance {n}"),
            Fault::Hang(n) if self.advances >= n => loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            },
            Fault::Slow(ms) => std::thread::sleep(std::time::Duration::from_millis(ms)),
            _ => {}
        }
        Ok(())
    }
    fn sample(&mut self, set: u32, out: &mut Vec<SampleRecord>) -> Result<(), MockError> {
        out.clear();
        let pts = self
            .probes
            .get(&set)
            .ok_or_else(|| MockError(format!("unknown probe set {set}")))?;
        out.extend(pts.iter().map(|p| SampleRecord {
            x: p[0],
            y: p[1],
            u: self.mean[0],
            v: self.mean[1],
            ..Default::default()
        }));
        Ok(())
    }
}

fn parse_fault(region: &str) -> Fault {
    if let Ok(only) = std::env::var("TD_FAULT_REGION") {
        if !only.is_empty() && only != region {
            return Fault::None;
        }
    }
    let spec = std::env::var("TD_FAULT").unwrap_or_default();
    let (kind, n) = spec.split_once(':').unwrap_or((spec.as_str(), "1"));
    let n: u64 = n.parse().unwrap_or(1);
    match kind {
        "exit" => Fault::Exit(n),
        "error" => Fault::Error(n),
        "panic" => Fault::Panic(n),
        "hang" => Fault::Hang(n),
        "slow" => Fault::Slow(n),
        _ => Fault::None,
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let fault = parse_fault(&cli.args.region);
    serve(&cli.args, |ctx| {
        Ok::<_, MockError>(Mock {
            dt: ctx.region.dt,
            t: 0.0,
            steps: 0,
            advances: 0,
            fault,
            mean: [0.0, 0.0],
            probes: HashMap::new(),
            stamp: ctx
                .out_dir
                .as_ref()
                .map(|d| d.join(format!("fault-{}.time", ctx.region.name))),
        })
    })
}
