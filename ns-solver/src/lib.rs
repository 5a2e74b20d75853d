//! 2D incompressible Navier–Stokes solver on a staggered (MAC) grid.
//!
//! Solves, in the x–y plane,
//!
//! ```text
//! ∂u/∂t + (u·∇)u = −∇p + ν ∇²u + f,      ∇·u = 0,
//! ```
//!
//! with u the velocity (length/time), p the kinematic pressure (pressure/density,
//! length²/time²), ν the kinematic viscosity (length²/time) and f a constant body force per unit
//! mass (length/time²), on a rectangle whose sides are periodic (in pairs) or carry Dirichlet
//! velocity (walls, or boundaries coupled to a particle region).
//!
//! Discretisation: second order in space (central differences on the MAC grid, divergence form
//! of the advection term), second order in time (BDF2 for the implicit diffusion, second-order
//! extrapolation of the explicit advection, incremental pressure correction in rotational form).
//! Linear systems are solved by aggregation-multigrid preconditioned CG ([`multigrid`]).

pub mod advection;
pub mod boundary;
pub mod error;
pub mod grid;
pub mod helmholtz;
pub mod multigrid;
pub(crate) mod par;
pub mod poisson;
pub mod solver;
pub mod vtk;

pub use boundary::{Side, SideKind};
pub use error::NsError;
pub use multigrid::{Multigrid, SolveStats, Stencil};
pub use solver::{NsConfig, NsSolver};
