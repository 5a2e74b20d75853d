//! iceoryx2 services of one run (ARCHITECTURE.md §3) and the two ends that use them.
//!
//! Per region `R` of run `ID` (all files of the run carry the prefix `td_<ID>_`, so two runs on
//! one machine never see each other):
//! - `td/ID/R/cmd`     coupler → solver, [`Command`]
//! - `td/ID/R/bc`      coupler → solver, `[PointValue]` with [`BcHeader`] (boundary values, probe sets)
//! - `td/ID/R/samples` solver → coupler, `[SampleRecord]` with [`SampleHeader`]
//! - `td/ID/R/status`  solver → coupler, [`Status`]
//! - `td/ID/R/wake`    event: coupler wakes the solver after publishing
//! - `td/ID/coupler/wake` event: every solver wakes the coupler after publishing
//!
//! Waiting is a blocking `timed_wait` on the event listener, never a busy poll. Buffers and
//! limits are set explicitly (the iceoryx2 defaults of 2 publishers and a buffer of 2 do not fit);
//! safe overflow is off, so nothing is overwritten silently.

use crate::error::{ProtoError, Result};
use crate::payload::*;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::time::Duration;

/// Largest number of messages waiting in any buffer of the protocol.
const BUFFER: usize = 256;

/// The iceoryx2 config of a run: the global prefix isolates its files.
pub fn run_config(run_id: &str) -> Result<Config> {
    let mut config = Config::default();
    let prefix = run_prefix(run_id);
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| ProtoError::ipc("prefix", &prefix, e))?;
    Ok(config)
}

/// File-name prefix of every shared-memory segment and state file of a run.
pub fn run_prefix(run_id: &str) -> String {
    format!("td_{run_id}_")
}

/// Service name `td/<run>/<region>/<channel>`.
pub fn service_name(run_id: &str, region: &str, channel: &str) -> String {
    format!("td/{run_id}/{region}/{channel}")
}

fn sname(s: &str) -> Result<ServiceName> {
    ServiceName::new(s).map_err(|e| ProtoError::ipc("service name", s, e))
}

/// Create the node of one process of a run.
pub fn create_node(run_id: &str, who: &str) -> Result<Node<ipc::Service>> {
    let config = run_config(run_id)?;
    let name = NodeName::new(who).map_err(|e| ProtoError::ipc("node name", who, e))?;
    NodeBuilder::new()
        .name(&name)
        .config(&config)
        // the coupler handles SIGINT/SIGTERM itself; solvers die with their parent
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ProtoError::ipc("node creation", who, e))
}

type CmdPub = Publisher<ipc::Service, Command, ()>;
type CmdSub = Subscriber<ipc::Service, Command, ()>;
type BcPub = Publisher<ipc::Service, [PointValue], BcHeader>;
type BcSub = Subscriber<ipc::Service, [PointValue], BcHeader>;
type SamplePub = Publisher<ipc::Service, [SampleRecord], SampleHeader>;
type SampleSub = Subscriber<ipc::Service, [SampleRecord], SampleHeader>;
type StatusPub = Publisher<ipc::Service, Status, ()>;
type StatusSub = Subscriber<ipc::Service, Status, ()>;

macro_rules! pubsub {
    ($node:expr, $name:expr, $t:ty) => {{
        let n = $name;
        $node
            .service_builder(&sname(&n)?)
            .publish_subscribe::<$t>()
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(2)
            .history_size(0)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(4)
            .enable_safe_overflow(false)
            .open_or_create()
            .map_err(|e| ProtoError::ipc("service open_or_create", &n, e))?
    }};
    ($node:expr, $name:expr, [$t:ty], $h:ty) => {{
        let n = $name;
        $node
            .service_builder(&sname(&n)?)
            .publish_subscribe::<[$t]>()
            .user_header::<$h>()
            .max_publishers(1)
            .max_subscribers(1)
            .max_nodes(2)
            .history_size(0)
            .subscriber_max_buffer_size(BUFFER)
            .subscriber_max_borrowed_samples(4)
            .enable_safe_overflow(false)
            .open_or_create()
            .map_err(|e| ProtoError::ipc("service open_or_create", &n, e))?
    }};
}

fn event_service(
    node: &Node<ipc::Service>,
    name: &str,
    max_notifiers: usize,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    node.service_builder(&sname(name)?)
        .event()
        .max_notifiers(max_notifiers)
        .max_listeners(1)
        .max_nodes(max_notifiers + 1)
        .open_or_create()
        .map_err(|e| ProtoError::ipc("event service open_or_create", name, e))
}

fn slice_publisher<
    T: std::fmt::Debug + ZeroCopySend + Copy,
    H: std::fmt::Debug + ZeroCopySend + Default,
>(
    svc: &iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, [T], H>,
    name: &str,
    max_len: usize,
) -> Result<Publisher<ipc::Service, [T], H>> {
    svc.publisher_builder()
        .initial_max_slice_len(max_len.max(1))
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .max_loaned_samples(4)
        .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
        .create()
        .map_err(|e| ProtoError::ipc("publisher creation", name, e))
}

fn publish_slice<
    T: std::fmt::Debug + ZeroCopySend + Copy,
    H: std::fmt::Debug + ZeroCopySend + Default,
>(
    p: &Publisher<ipc::Service, [T], H>,
    name: &str,
    header: H,
    data: &[T],
) -> Result<()> {
    let mut s = p
        .loan_slice_uninit(data.len())
        .map_err(|e| ProtoError::ipc("loan", name, e))?;
    *s.user_header_mut() = header;
    let s = s.write_from_slice(data);
    s.send().map_err(|e| ProtoError::ipc("send", name, e))?;
    Ok(())
}

/// Which end of a region's channels [`open_region`] opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum End {
    /// The coupler: publishes `cmd` and `bc` (slices up to `max_bc` records), subscribes to
    /// `samples` and `status`, notifies `wake`.
    Coupler {
        /// Longest bc slice.
        max_bc: usize,
    },
    /// The solver: the mirror image (samples slices up to `max_samples` records), listens on
    /// `wake`.
    Solver {
        /// Longest samples slice.
        max_samples: usize,
    },
}

/// The names of a region's four pub/sub services (docs/protocol.md), for its ports and errors.
#[derive(Debug, Clone)]
struct ServiceNames {
    /// `td/<run>/<region>/cmd`: commands, coupler → solver.
    cmd: String,
    /// `…/bc`: boundary values, coupler → solver.
    bc: String,
    /// `…/samples`: sampled values, solver → coupler.
    samples: String,
    /// `…/status`: status replies, solver → coupler.
    status: String,
}

impl ServiceNames {
    fn of(run_id: &str, region: &str) -> Self {
        ServiceNames {
            cmd: service_name(run_id, region, "cmd"),
            bc: service_name(run_id, region, "bc"),
            samples: service_name(run_id, region, "samples"),
            status: service_name(run_id, region, "status"),
        }
    }
}

/// The ports of one end of a region's channels: each service's publisher or subscriber,
/// whichever `End` owns (the other is `None`), and the wake event port.
struct Ports {
    names: ServiceNames,
    cmd_pub: Option<CmdPub>,
    cmd_sub: Option<CmdSub>,
    bc_pub: Option<BcPub>,
    bc_sub: Option<BcSub>,
    samples_pub: Option<SamplePub>,
    samples_sub: Option<SampleSub>,
    status_pub: Option<StatusPub>,
    status_sub: Option<StatusSub>,
    wake_notify: Option<Notifier<ipc::Service>>,
    wake_listen: Option<Listener<ipc::Service>>,
}

/// A ports field that `open_region` sets for this end.
fn port<T>(p: Option<T>, name: &str) -> Result<T> {
    p.ok_or_else(|| {
        ProtoError::Protocol(format!(
            "internal: port of service `{name}` not opened for this end of the channels"
        ))
    })
}

/// Open (or create) the `cmd`, `bc`, `samples`, `status` and `wake` services of `region` in run
/// `run_id`, with the attributes of docs/protocol.md, and the ports of `end` on them: the one
/// routine both ends use, so the two can never disagree on a service's attributes.
fn open_region(node: &Node<ipc::Service>, run_id: &str, region: &str, end: End) -> Result<Ports> {
    let names = ServiceNames::of(run_id, region);
    let cmd_svc = pubsub!(node, names.cmd.clone(), Command);
    let bc_svc = pubsub!(node, names.bc.clone(), [PointValue], BcHeader);
    let s_svc = pubsub!(node, names.samples.clone(), [SampleRecord], SampleHeader);
    let st_svc = pubsub!(node, names.status.clone(), Status);
    let wname = service_name(run_id, region, "wake");
    let wake_svc = event_service(node, &wname, 1)?;
    macro_rules! subscriber {
        ($svc:expr, $name:expr) => {
            $svc.subscriber_builder()
                .buffer_size(BUFFER)
                .create()
                .map_err(|e| ProtoError::ipc("subscriber creation", $name, e))?
        };
    }
    macro_rules! fixed_publisher {
        ($svc:expr, $name:expr) => {
            $svc.publisher_builder()
                .max_loaned_samples(2)
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .create()
                .map_err(|e| ProtoError::ipc("publisher creation", $name, e))?
        };
    }
    let mut p = Ports {
        names: names.clone(),
        cmd_pub: None,
        cmd_sub: None,
        bc_pub: None,
        bc_sub: None,
        samples_pub: None,
        samples_sub: None,
        status_pub: None,
        status_sub: None,
        wake_notify: None,
        wake_listen: None,
    };
    match end {
        End::Coupler { max_bc } => {
            p.cmd_pub = Some(fixed_publisher!(cmd_svc, &names.cmd));
            p.bc_pub = Some(slice_publisher(&bc_svc, &names.bc, max_bc)?);
            p.samples_sub = Some(subscriber!(s_svc, &names.samples));
            p.status_sub = Some(subscriber!(st_svc, &names.status));
            p.wake_notify = Some(
                wake_svc
                    .notifier_builder()
                    .create()
                    .map_err(|e| ProtoError::ipc("notifier creation", &wname, e))?,
            );
        }
        End::Solver { max_samples } => {
            p.cmd_sub = Some(subscriber!(cmd_svc, &names.cmd));
            p.bc_sub = Some(subscriber!(bc_svc, &names.bc));
            p.samples_pub = Some(slice_publisher(&s_svc, &names.samples, max_samples)?);
            p.status_pub = Some(fixed_publisher!(st_svc, &names.status));
            p.wake_listen = Some(
                wake_svc
                    .listener_builder()
                    .create()
                    .map_err(|e| ProtoError::ipc("listener creation", &wname, e))?,
            );
        }
    }
    Ok(p)
}

/// The solver's end of its region's channels.
pub struct SolverEnd {
    /// Run id.
    pub run_id: String,
    run: u64,
    node: Node<ipc::Service>,
    cmd: CmdSub,
    bc: BcSub,
    samples: SamplePub,
    status: StatusPub,
    wake: Listener<ipc::Service>,
    notify: Notifier<ipc::Service>,
    names: ServiceNames,
}

/// One received bulk `bc` message.
pub struct BcMessage {
    /// Header.
    pub header: BcHeader,
    /// Records.
    pub records: Vec<PointValue>,
}

impl SolverEnd {
    /// Open the channels of `region` in run `run_id`; `n_regions` sizes the shared wake event.
    pub fn open(run_id: &str, region: &str, n_regions: usize, max_samples: usize) -> Result<Self> {
        let node = create_node(run_id, &format!("td-{region}"))?;
        let p = open_region(&node, run_id, region, End::Solver { max_samples })?;
        let names = p.names.clone();
        let cmd = port(p.cmd_sub, &names.cmd)?;
        let bc = port(p.bc_sub, &names.bc)?;
        let samples = port(p.samples_pub, &names.samples)?;
        let status = port(p.status_pub, &names.status)?;
        let wake = port(p.wake_listen, "wake")?;
        let cname = service_name(run_id, "coupler", "wake");
        let notify = event_service(&node, &cname, n_regions.max(1))?
            .notifier_builder()
            .create()
            .map_err(|e| ProtoError::ipc("notifier creation", &cname, e))?;
        Ok(SolverEnd {
            run_id: run_id.to_string(),
            run: run_hash(run_id),
            node,
            cmd,
            bc,
            samples,
            status,
            wake,
            notify,
            names,
        })
    }

    /// Block until the coupler signals or `timeout` passes (or a signal arrives).
    pub fn wait(&self, timeout: Duration) -> Result<()> {
        timed_wait(&self.wake, timeout, "wake")
    }

    /// Next command, if any.
    pub fn next_command(&self) -> Result<Option<Command>> {
        Ok(self
            .cmd
            .receive()
            .map_err(|e| ProtoError::ipc("receive", &self.names.cmd, e))?
            .map(|s| *s.payload()))
    }

    /// Next bulk bc message, if any.
    pub fn next_bc(&self) -> Result<Option<BcMessage>> {
        let Some(s) = self
            .bc
            .receive()
            .map_err(|e| ProtoError::ipc("receive", &self.names.bc, e))?
        else {
            return Ok(None);
        };
        let header = *s.user_header();
        if header.run != self.run {
            return Err(ProtoError::Protocol(format!(
                "bc message of another run on {}",
                self.names.bc
            )));
        }
        Ok(Some(BcMessage {
            header,
            records: s.payload().to_vec(),
        }))
    }

    /// Publish one probe set's samples.
    pub fn publish_samples(&self, mut header: SampleHeader, data: &[SampleRecord]) -> Result<()> {
        header.run = self.run;
        header.len = data.len() as u32;
        publish_slice(&self.samples, &self.names.samples, header, data)?;
        Ok(())
    }

    /// Publish samples with `header` exactly as given (run hash and length unchecked): for
    /// tests of the coupler's rejection of malformed messages.
    #[doc(hidden)]
    pub fn publish_samples_unchecked(
        &self,
        header: SampleHeader,
        data: &[SampleRecord],
    ) -> Result<()> {
        publish_slice(&self.samples, &self.names.samples, header, data)
    }

    /// The run hash stamped in this end's headers.
    pub fn run_hash(&self) -> u64 {
        self.run
    }

    /// Publish a status and wake the coupler.
    pub fn publish_status(&self, status: Status) -> Result<()> {
        self.status
            .send_copy(status)
            .map_err(|e| ProtoError::ipc("send", &self.names.status, e))?;
        self.notify()
    }

    /// Wake the coupler.
    pub fn notify(&self) -> Result<()> {
        self.notify
            .notify()
            .map_err(|e| ProtoError::ipc("notify", "coupler/wake", e))?;
        Ok(())
    }

    /// The node (for diagnostics).
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }
}

/// The coupler's end of one region's channels.
pub struct RegionLink {
    /// Region name.
    pub region: String,
    /// Region index in the case.
    pub index: u32,
    run: u64,
    cmd: CmdPub,
    bc: BcPub,
    samples: SampleSub,
    status: StatusSub,
    wake: Notifier<ipc::Service>,
    names: ServiceNames,
    seq: u64,
    iteration: u64,
}

/// One received samples message.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SampleMessage {
    /// Header.
    pub header: SampleHeader,
    /// Records.
    pub records: Vec<SampleRecord>,
}

impl RegionLink {
    /// Create (or open) the channels of `region`; `max_bc` is the longest bc slice it will send.
    pub fn open(
        node: &Node<ipc::Service>,
        run_id: &str,
        region: &str,
        index: u32,
        max_bc: usize,
    ) -> Result<Self> {
        let p = open_region(node, run_id, region, End::Coupler { max_bc })?;
        let names = p.names.clone();
        let cmd = port(p.cmd_pub, &names.cmd)?;
        let bc = port(p.bc_pub, &names.bc)?;
        let samples = port(p.samples_sub, &names.samples)?;
        let status = port(p.status_sub, &names.status)?;
        let wake = port(p.wake_notify, "wake")?;
        Ok(RegionLink {
            region: region.to_string(),
            index,
            run: run_hash(run_id),
            cmd,
            bc,
            samples,
            status,
            wake,
            names,
            seq: 0,
            iteration: 0,
        })
    }

    /// Send a bulk bc message (does not wake the solver; [`RegionLink::command`] does).
    pub fn send_bc(
        &self,
        kind: BcKind,
        index: u32,
        iteration: u64,
        units: (f64, f64),
        data: &[PointValue],
    ) -> Result<()> {
        let header = BcHeader {
            run: self.run,
            iteration,
            region: self.index,
            kind: kind as u32,
            index,
            len: data.len() as u32,
            length_unit: units.0,
            velocity_unit: units.1,
        };
        publish_slice(&self.bc, &self.names.bc, header, data)
    }

    /// Send a command and wake the solver; returns its sequence number.
    pub fn command(
        &mut self,
        kind: CommandKind,
        flags: u32,
        iteration: u64,
        steps: u64,
        tau: f64,
    ) -> Result<u64> {
        self.seq += 1;
        self.iteration = iteration;
        let c = Command {
            kind: kind as u32,
            flags,
            seq: self.seq,
            iteration,
            steps,
            tau,
        };
        self.cmd
            .send_copy(c)
            .map_err(|e| ProtoError::ipc("send", &self.names.cmd, e))?;
        self.wake()?;
        Ok(self.seq)
    }

    /// Sequence number of the last command sent.
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// Continue the sequence numbers after `seq` (a resumed run, so that they go on as in
    /// the run that wrote the checkpoint).
    pub fn continue_after(&mut self, seq: u64) {
        self.seq = seq;
    }

    /// Sequence number and iteration of the last command sent (what every status and sample
    /// message of the solver must answer).
    pub fn last_command(&self) -> (u64, u64) {
        (self.seq, self.iteration)
    }

    /// Wake the solver.
    pub fn wake(&self) -> Result<()> {
        self.wake
            .notify()
            .map_err(|e| ProtoError::ipc("notify", &self.names.cmd, e))?;
        Ok(())
    }

    /// Next status message, if any.
    pub fn next_status(&self) -> Result<Option<Status>> {
        Ok(self
            .status
            .receive()
            .map_err(|e| ProtoError::ipc("receive", &self.names.status, e))?
            .map(|s| *s.payload()))
    }

    /// Next samples message, if any.
    pub fn next_samples(&self) -> Result<Option<SampleMessage>> {
        let Some(s) = self
            .samples
            .receive()
            .map_err(|e| ProtoError::ipc("receive", &self.names.samples, e))?
        else {
            return Ok(None);
        };
        let header = *s.user_header();
        if header.run != self.run {
            return Err(ProtoError::Protocol(format!(
                "region `{}` sent samples with field `run` = {:#x}, not this run's {:#x} (on {}); not applied",
                self.region, header.run, self.run, self.names.samples
            )));
        }
        Ok(Some(SampleMessage {
            header,
            records: s.payload().to_vec(),
        }))
    }
}

/// The coupler's wake listener (one for all regions).
pub struct CouplerWake {
    listener: Listener<ipc::Service>,
}

impl CouplerWake {
    /// Create the listener of `td/<run>/coupler/wake`.
    pub fn open(node: &Node<ipc::Service>, run_id: &str, n_regions: usize) -> Result<Self> {
        let name = service_name(run_id, "coupler", "wake");
        let listener = event_service(node, &name, n_regions.max(1))?
            .listener_builder()
            .create()
            .map_err(|e| ProtoError::ipc("listener creation", &name, e))?;
        Ok(CouplerWake { listener })
    }

    /// Block until a solver signals or `timeout` passes (or a signal arrives).
    pub fn wait(&self, timeout: Duration) -> Result<()> {
        timed_wait(&self.listener, timeout, "coupler/wake")
    }
}

/// A wait on an event listener. A wait that a signal cut short (EINTR: SIGSTOP and SIGCONT,
/// Ctrl-Z and `fg`, or a handled SIGINT) is an early wake-up, not a failure: every caller
/// loops and looks at its messages, its deadlines and its interrupt flag after a wait.
fn timed_wait(listener: &Listener<ipc::Service>, timeout: Duration, name: &str) -> Result<()> {
    match listener.timed_wait(|_| {}, timeout) {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(ProtoError::ipc("wait", name, e)),
    }
}
