//! A particle region started from a mean flow instead of rest: every particle's velocity is
//! shifted by the field at its position, v_i ← v_i + u(x_i, y_i), so that the Maxwellian about
//! zero the fluid was built with becomes one about the local flow (region units).

use crate::storage::Particles;

/// Shift every particle's in-plane velocity by `u(x, y)` (positions and velocities in the
/// region's units, its box frame).
pub fn add_flow(p: &mut Particles, u: impl Fn(f64, f64) -> [f64; 2]) {
    for i in 0..p.len() {
        let [a, b] = u(p.x[i], p.y[i]);
        p.vx[i] += a;
        p.vy[i] += b;
    }
}
