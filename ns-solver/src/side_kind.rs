//! What a side of the rectangle is.

/// What a side is. `Wall` and `Coupled` both impose Dirichlet velocity; the flux compatibility
/// correction acts on `Coupled` sides (or on all Dirichlet sides if none is coupled).
/// `Periodic` must be paired: Left with Right, Bottom with Top.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SideKind {
    /// Periodic image of the opposite side.
    Periodic,
    /// Solid wall with a prescribed (possibly moving) velocity.
    Wall,
    /// Dirichlet velocity from a coupled (particle) region.
    Coupled,
}
