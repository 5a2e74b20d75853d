//! The neighbour list of one x-slab of cells and the force buffers of its pairs: the unit of
//! the slab-parallel force loop ([`crate::verlet`]), built by [`crate::list_build`] and swept by
//! [`crate::pair_pass`].

/// Neighbour list of one x-slab of cells.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub(crate) struct Slab {
    /// Particle range `lo..hi` of the slab (sorted order at the last build).
    pub lo: usize,
    pub hi: usize,
    /// `js[off[k]..off[k + 1]]` are the neighbours of particle `lo + k`.
    pub off: Vec<u32>,
    pub js: Vec<u32>,
    /// First particle of the next slab, `usize::MAX` if none.
    pub next_lo: usize,
    /// Forces of this slab's pairs on its own particles (`0..hi - lo`), then on the next
    /// slab's particles.
    pub buf: [Vec<f64>; 3],
    /// Sum of r_ij · F_ij over this slab's pairs at the last evaluation.
    pub virial: f64,
}
