//! Specular reflection at every face, Eq. (6), as a [`BoundaryModel`]: a particle beyond a
//! face after the drift is reflected in the frame of the face's bin velocity.

use crate::boundary::FaceBoundary;
use crate::fix::{BoundaryModel, Crossing, Setup};
use crate::reflection::reflect;
use crate::simbox::SimBox;

/// Reflection (6a, 6b) at all faces of the region.
#[derive(Clone, Copy, Debug)]
pub struct Reflection;

impl BoundaryModel for Reflection {
    fn build(setup: &Setup) -> Option<Self> {
        (!setup.faces.is_empty()).then_some(Reflection)
    }

    fn describe(&self, faces: &[FaceBoundary]) -> (&'static str, Vec<bool>) {
        ("reflection (Eq. 6)", vec![true; faces.len()])
    }

    #[inline]
    fn post_drift(&self, face: &FaceBoundary, bx: &SimBox, c: &mut Crossing) {
        let xb = face.face().position(bx);
        let vbc = face.velocity[c.bin][c.axis];
        match reflect(c.old, c.new, c.v, xb, vbc, c.dt) {
            Some((x, vr)) => {
                let dvr = vr - c.v;
                c.new = x;
                c.v = vr;
                c.pv += dvr;
            }
            None => {
                // numerical corner case: mirror about the plane
                c.new = 2.0 * xb - c.new;
                let vr = 2.0 * vbc - c.v;
                c.pv += vr - c.v;
                c.v = vr;
            }
        }
    }
}
