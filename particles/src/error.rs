//! The error of building or driving a particle [`crate::System`].

use thiserror::Error;

#[derive(Debug, Error)]
pub enum SystemError {
    #[error("axis {axis} is periodic but has a face spec ({face})")]
    FaceOnPeriodicAxis { axis: usize, face: &'static str },
    #[error("non-periodic axis {0} needs face specs on both sides")]
    MissingFace(usize),
    #[error("periodic box length {len} along axis {axis} is shorter than 2 r_c = {two_rc}")]
    BoxTooSmall { axis: usize, len: f64, two_rc: f64 },
    #[error("invalid parameter: {0}")]
    Invalid(String),
    #[error("thread pool: {0}")]
    Pool(String),
    #[error("face {0} is not a boundary of this region")]
    NoSuchFace(&'static str),
    #[error("face {face} has {expected} bins, got {got} velocities")]
    BinCount {
        face: &'static str,
        expected: usize,
        got: usize,
    },
}
