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
//! velocity (walls, or boundaries coupled to a particle region), optionally with a mask of
//! inactive (solid) cells whose edges are walls at rest ([`NsSolver::set_inactive`]), or an
//! excluded rectangle whose edges carry Dirichlet velocity like the sides
//! ([`NsSolver::set_excluded`], e.g. an L-shaped cavity next to a coupled particle region).
//!
//! Discretisation: second order in space (central differences on the MAC grid, divergence form
//! of the advection term), second order in time (BDF2 for the implicit diffusion, second-order
//! extrapolation of the explicit advection, incremental pressure correction in rotational form).
//! Linear systems are solved by aggregation-multigrid preconditioned CG ([`multigrid`]).
//!
//! ```
//! use ns_solver::{NsConfig, NsSolver, Side, SideKind};
//! // Lid-driven cavity, Re = 100, on 32² cells.
//! let cfg = NsConfig {
//!     nx: 32, ny: 32, x: [0.0, 1.0], y: [0.0, 1.0], nu: 0.01, dt: 0.01,
//!     body_force: [0.0, 0.0], sides: [SideKind::Wall; 4],
//! };
//! let mut ns = NsSolver::new(cfg)?;
//! ns.set_side_uniform(Side::Top, 1.0, 0.0)?;
//! ns.advance(10)?;
//! assert_eq!(ns.velocity_at(0.5, 1.0), [1.0, 0.0]); // the wall velocity on the lid
//! assert!(ns.max_divergence() < 1e-8);
//! # Ok::<(), ns_solver::NsError>(())
//! ```
//!
//! Layout: [`grid`] (MAC geometry, padded arrays, active-cell flags), [`side`] (sides, their
//! kinds, sample lines), [`boundary`] (side Dirichlet data, flux correction, ghosts), [`inner`]
//! (the Dirichlet edges of an excluded rectangle), [`advection`], [`helmholtz`] (implicit
//! viscous step), [`poisson`] (projection), [`multigrid`] (the linear solver), [`solver`] (time
//! stepping, public API), [`vtk`] (output), [`error`].

pub mod advection;
pub mod boundary;
pub mod case_keys;
pub mod coupled;
pub mod error;
pub mod grid;
pub mod helmholtz;
pub mod inner;
pub mod multigrid;
pub(crate) mod par;
pub mod poisson;
pub mod side_kind;
pub mod side_line;
pub mod solver;
pub mod vtk;

pub use boundary::{Side, SideKind};
pub use error::NsError;
pub use multigrid::{Multigrid, SolveStats, Stencil};
pub use solver::{NsConfig, NsSolver};
