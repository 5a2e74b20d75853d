//! Payload types that travel on the iceoryx2 services. Each is `#[repr(C)]`, zero-copy and
//! carries an explicit type name; they are defined only here, so that every process agrees on
//! their layout (ARCHITECTURE.md §3).

use crate::case::SolverKind;
use crate::error::ProtoError;
use iceoryx2::prelude::ZeroCopySend;

/// Longest text a [`Status`] message carries (UTF-8, truncated on a character boundary).
pub const STATUS_TEXT: usize = 240;

/// What a [`Command`] asks a solver to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandKind {
    /// Advance by `steps` steps of dt (τ = steps·dt), then publish every probe set.
    Advance = 1,
    /// Publish every probe set for the current state without advancing.
    Sample = 2,
    /// Write output files into the run folder, then report `Finished`.
    Finish = 3,
    /// Exit now.
    Shutdown = 4,
    /// Write the solver's state to its checkpoint file of exchange `iteration`
    /// ([`crate::checkpoint::region_file`] in the run folder), then report `Done`.
    Checkpoint = 5,
    /// Replace the solver's state with its checkpoint file of exchange `iteration`, then
    /// report `Done`.
    Restore = 6,
}

impl TryFrom<u32> for CommandKind {
    type Error = ProtoError;
    /// Decode a wire value; an unknown one is a protocol error naming it (the receiver adds
    /// the sender).
    fn try_from(v: u32) -> Result<Self, ProtoError> {
        Ok(match v {
            1 => Self::Advance,
            2 => Self::Sample,
            3 => Self::Finish,
            4 => Self::Shutdown,
            5 => Self::Checkpoint,
            6 => Self::Restore,
            _ => {
                return Err(ProtoError::Protocol(format!(
                    "unknown command kind {v} (known: 1, 2, 3, 4, 5, 6)"
                )))
            }
        })
    }
}

impl CommandKind {
    /// Decode a wire value (None when unknown; [`TryFrom`] says which).
    pub fn from_u32(v: u32) -> Option<Self> {
        Self::try_from(v).ok()
    }
}

/// Flag on [`Command::flags`]: keep accumulating samples from earlier advances (final averaging)
/// instead of starting a new averaging window.
pub const FLAG_ACCUMULATE: u32 = 1;

/// Coupler → solver control message (fixed size).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("td_Command_v1")]
#[repr(C)]
pub struct Command {
    /// [`CommandKind`] as u32.
    pub kind: u32,
    /// Bit set of `FLAG_*`.
    pub flags: u32,
    /// Sequence number; the solver echoes it in its reply.
    pub seq: u64,
    /// Schwarz iteration this command belongs to.
    pub iteration: u64,
    /// Number of steps to take (Advance).
    pub steps: u64,
    /// τ in the region's time units (steps·dt), for checking.
    pub tau: f64,
}

/// What a bulk message on the `bc` channel holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum BcKind {
    /// Dirichlet velocity values for boundary `boundary` at the given points.
    Values = 0,
    /// Definition of probe set `set`: points (u, v unused) at which to sample from now on.
    Probes = 1,
    /// Tangential stress (u = τ_x, v = τ_y: force per unit area on this region's fluid) to apply
    /// at the zero-overlap interface on side `index`, at the given points.
    Stress = 2,
}

impl TryFrom<u32> for BcKind {
    type Error = ProtoError;
    /// Decode a wire value; an unknown one is a protocol error naming it (the receiver adds
    /// the sender).
    fn try_from(v: u32) -> Result<Self, ProtoError> {
        Ok(match v {
            0 => Self::Values,
            1 => Self::Probes,
            2 => Self::Stress,
            _ => {
                return Err(ProtoError::Protocol(format!(
                    "unknown bc kind {v} (known: 0, 1, 2)"
                )))
            }
        })
    }
}

/// User header of a `bc` message.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend)]
#[type_name("td_BcHeader_v1")]
#[repr(C)]
pub struct BcHeader {
    /// Hash of the run id (guards against crossed wires).
    pub run: u64,
    /// Schwarz iteration.
    pub iteration: u64,
    /// Index of the receiving region in the case.
    pub region: u32,
    /// [`BcKind`] as u32.
    pub kind: u32,
    /// Boundary index (side 0 left, 1 right, 2 bottom, 3 top) for Values; set id for Probes.
    pub index: u32,
    /// Number of records.
    pub len: u32,
    /// Region length unit per case length unit (positions are already in region units).
    pub length_unit: f64,
    /// Region velocity unit per case velocity unit (values are already in region units).
    pub velocity_unit: f64,
}

/// A point with a velocity, in the receiving region's units.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("td_PointValue_v1")]
#[repr(C)]
pub struct PointValue {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// Velocity u.
    pub u: f64,
    /// Velocity v.
    pub v: f64,
}

/// User header of a `samples` message.
#[derive(Debug, Clone, Copy, Default, ZeroCopySend, serde::Serialize, serde::Deserialize)]
#[type_name("td_SampleHeader_v1")]
#[repr(C)]
pub struct SampleHeader {
    /// Hash of the run id.
    pub run: u64,
    /// Sequence number of the command that produced it.
    pub seq: u64,
    /// Schwarz iteration.
    pub iteration: u64,
    /// Probe set id.
    pub set: u32,
    /// Number of records.
    pub len: u32,
    /// Region time at the end of the window.
    pub time: f64,
    /// Steps averaged over (0 = instantaneous continuum values).
    pub window_steps: u64,
}

/// A sampled velocity at one probe point, in the sampling region's units.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
#[type_name("td_SampleRecord_v1")]
#[repr(C)]
pub struct SampleRecord {
    /// x of the probe.
    pub x: f64,
    /// y of the probe.
    pub y: f64,
    /// Mean u over the window.
    pub u: f64,
    /// Mean v over the window.
    pub v: f64,
    /// Variance of single-particle u in the sampling cell (0 for a continuum).
    pub var_u: f64,
    /// Variance of single-particle v.
    pub var_v: f64,
    /// Particle samples averaged (0 for a continuum).
    pub count: f64,
    /// Number density in the sampling cell (0 for a continuum).
    pub density: f64,
}

/// Kind of a [`Status`] message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum StatusKind {
    /// Ports are up; the solver waits for probes and commands.
    Ready = 1,
    /// The command `seq` is complete (and its samples are published).
    Done = 2,
    /// Still working on `seq` (sent at least every ~0.5 s during long work).
    Heartbeat = 3,
    /// The solver failed; `text` says why. It exits non-zero right after.
    Error = 4,
    /// Output written after `Finish`; the solver exits.
    Finished = 5,
}

impl TryFrom<u32> for StatusKind {
    type Error = ProtoError;
    /// Decode a wire value; an unknown one is a protocol error naming it (the receiver adds
    /// the sender).
    fn try_from(v: u32) -> Result<Self, ProtoError> {
        Ok(match v {
            1 => Self::Ready,
            2 => Self::Done,
            3 => Self::Heartbeat,
            4 => Self::Error,
            5 => Self::Finished,
            _ => {
                return Err(ProtoError::Protocol(format!(
                    "unknown status kind {v} (known: 1, 2, 3, 4, 5)"
                )))
            }
        })
    }
}

impl StatusKind {
    /// Decode a wire value (None when unknown; [`TryFrom`] says which).
    pub fn from_u32(v: u32) -> Option<Self> {
        Self::try_from(v).ok()
    }
}

/// Flag on [`Health::flags`]: the record holds values (a solver that leaves it 0 sends no
/// health; the coupler's verdict for it is "unknown").
pub const HEALTH_PRESENT: u32 = 1;
/// Flag on [`Health::flags`]: `energy_drift` holds a value (an energy-conserving region).
pub const HEALTH_ENERGY: u32 = 2;

/// Time (region units) a particle region averages its block densities over before it reports
/// them in [`Health::density_max`] and [`Health::density_min`].
pub const HEALTH_DENSITY_TIME: f64 = 5.0;

/// Health of a particle region at the end of an `Advance` or `Sample` (docs/health.md), in
/// the region's own units. All zero (`flags` = 0) for a solver that does not report health.
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("td_Health_v3")]
#[repr(C)]
pub struct Health {
    /// Bit set of `HEALTH_*`.
    pub flags: u32,
    /// Density blocks `density_min`/`density_max` range over.
    pub blocks: u32,
    /// Kinetic temperature k_BT = Σ m |v − v̄_b|² / dof of the particles now, v̄_b the mean
    /// velocity of the particle's sampling bin b (energy units).
    pub temperature: f64,
    /// Degrees of freedom of `temperature`: 3 (N − occupied bins).
    pub dof: f64,
    /// The fluid's k_BT (the thermostat's target), energy units.
    pub temperature_target: f64,
    /// Change of the total energy per particle over the window, in units of `temperature_target`
    /// (valid with [`HEALTH_ENERGY`] only).
    pub energy_drift: f64,
    /// Mean number density N/V of the region.
    pub density_mean: f64,
    /// Largest block number density, averaged over `density_steps` steps.
    pub density_max: f64,
    /// Smallest block number density, same average.
    pub density_min: f64,
    /// Steps the block densities are averaged over.
    pub density_steps: u64,
    /// Particles inserted since the region was built.
    pub inserted: u64,
    /// Particles deleted since the region was built.
    pub deleted: u64,
    /// Particles when the region was built.
    pub initial_particles: u64,
    /// Particles with a non-finite position or velocity now.
    pub nonfinite: u64,
    /// Insertions the region was asked for but could not place (e.g. USHER found no site)
    /// since it was built: flux of the imposed normal velocity that was not delivered.
    pub failed_insertions: u64,
    /// Centre (x, y) of the block of `density_max`: a region position (case position × the
    /// region's length unit, as the probe points).
    pub density_max_at: [f64; 2],
    /// Centre (x, y) of the block of `density_min`, as `density_max_at`.
    pub density_min_at: [f64; 2],
}

/// Solver → coupler status (fixed size).
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("td_Status_v5")]
#[repr(C)]
pub struct Status {
    /// [`StatusKind`] as u32.
    pub kind: u32,
    /// Length of `text` in bytes.
    pub text_len: u32,
    /// On `Ready`: the model the solver runs, [`SolverKind::to_u32`] (0 = not stated).
    pub solver: u32,
    /// Sequence number of the command this answers.
    pub seq: u64,
    /// Steps taken since start.
    pub steps: u64,
    /// Particles in the region (0 for a continuum).
    pub particles: u64,
    /// Wall time spent computing (not waiting) since start, seconds.
    pub compute_s: f64,
    /// Compatibility (net-flux) correction last applied to Dirichlet data, velocity units.
    pub flux_correction: f64,
    /// Free text (error message, solver name on Ready).
    pub text: [u8; STATUS_TEXT],
    /// On `Done`: the region's health (all zero when the solver reports none).
    pub health: Health,
}

impl Status {
    /// A status with `text` (truncated to [`STATUS_TEXT`] bytes on a char boundary).
    pub fn new(kind: StatusKind, seq: u64, text: &str) -> Self {
        let mut buf = [0u8; STATUS_TEXT];
        let mut n = text.len().min(STATUS_TEXT);
        while !text.is_char_boundary(n) {
            n -= 1;
        }
        buf[..n].copy_from_slice(&text.as_bytes()[..n]);
        Status {
            kind: kind as u32,
            text_len: n as u32,
            solver: 0,
            seq,
            steps: 0,
            particles: 0,
            compute_s: 0.0,
            flux_correction: 0.0,
            text: buf,
            health: Health::default(),
        }
    }
    /// The text as a string.
    pub fn text(&self) -> String {
        let n = (self.text_len as usize).min(STATUS_TEXT);
        String::from_utf8_lossy(&self.text[..n]).into_owned()
    }
}

impl SolverKind {
    /// Wire value in [`Status::solver`].
    pub fn to_u32(self) -> u32 {
        match self {
            SolverKind::Ns => 1,
            SolverKind::Dpd => 2,
            SolverKind::Md => 3,
        }
    }
    /// Decode a wire value (None for 0 or an unknown value).
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            1 => SolverKind::Ns,
            2 => SolverKind::Dpd,
            3 => SolverKind::Md,
            _ => return None,
        })
    }
}

/// A stable 64-bit hash (FNV-1a) of a run id, stamped in every header.
pub fn run_hash(run_id: &str) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in run_id.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_kinds_round_trip_and_unknown_ones_are_named() {
        for k in [BcKind::Values, BcKind::Probes, BcKind::Stress] {
            assert_eq!(BcKind::try_from(k as u32).ok(), Some(k));
        }
        for v in 1..=6 {
            assert_eq!(CommandKind::try_from(v).map(|k| k as u32).ok(), Some(v));
        }
        for v in 1..=5 {
            assert_eq!(StatusKind::try_from(v).map(|k| k as u32).ok(), Some(v));
        }
        for (e, what) in [
            (BcKind::try_from(3).err(), "unknown bc kind 3"),
            (CommandKind::try_from(0).err(), "unknown command kind 0"),
            (StatusKind::try_from(99).err(), "unknown status kind 99"),
        ] {
            let e = e.map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(what), "{e}");
        }
    }
}
