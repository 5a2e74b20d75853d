//! Specular reflection in the frame of the moving boundary, Eq. (6) of Fedosov & Karniadakis
//! (2009): only the normal component changes.

/// Reflect one coordinate across a boundary plane at `x_bc` moving (normally) with `v_bc`.
///
/// `x_old`, `x_new`: the particle's normal coordinate before and after the drift of length
/// `dt`; `v`: its normal velocity. If the particle met the boundary during the step
/// (0 <= t' <= dt, t' = (x_old - x_bc)/(v_bc - u) with u the drift velocity), returns
/// `Some((x, v'))` with v' = 2 v_bc - v (6a) and x = x_old + t' u + (dt - t') (2 v_bc - u) (6b).
#[inline]
pub fn reflect(
    x_old: f64,
    x_new: f64,
    v: f64,
    x_bc: f64,
    v_bc: f64,
    dt: f64,
) -> Option<(f64, f64)> {
    let u = (x_new - x_old) / dt;
    let denom = v_bc - u;
    if denom == 0.0 {
        return None;
    }
    let t = (x_old - x_bc) / denom;
    if !(0.0..=dt).contains(&t) {
        return None;
    }
    let u_ref = 2.0 * v_bc - u;
    Some((x_old + t * u + (dt - t) * u_ref, 2.0 * v_bc - v))
}
