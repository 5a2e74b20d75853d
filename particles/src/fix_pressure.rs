//! Boundary pressure force, Eq. (7), as a [`BoundaryModel`]: F_p(h) along the inward normal on
//! a particle at distance h < r_c from every face whose spec asks for it, once a table is set.

use crate::boundary::FaceBoundary;
use crate::fix::{BoundaryModel, Near, Setup};
use crate::pressure_force::PressureTable;
use std::sync::Arc;

/// F_p(h) per face slot.
#[derive(Clone, Debug)]
pub struct PressureForce {
    /// Faces with `FaceSpec::pressure`.
    wanted: Vec<bool>,
    tables: Vec<Option<Arc<PressureTable>>>,
}

impl PressureForce {
    /// Use `table` at every face that asks for the pressure force.
    pub fn set_table(&mut self, table: Arc<PressureTable>) {
        for (t, &w) in self.tables.iter_mut().zip(&self.wanted) {
            if w {
                *t = Some(Arc::clone(&table));
            }
        }
    }
}

impl BoundaryModel for PressureForce {
    fn build(setup: &Setup) -> Option<Self> {
        let wanted: Vec<bool> = setup.faces.iter().map(|f| f.spec.pressure).collect();
        wanted.iter().any(|&w| w).then(|| PressureForce {
            tables: vec![None; wanted.len()],
            wanted,
        })
    }

    fn describe(&self, _faces: &[FaceBoundary]) -> (&'static str, Vec<bool>) {
        ("boundary pressure force (Eq. 7)", self.wanted.clone())
    }

    #[inline]
    fn external_force(&self, at: &Near<'_>, f: &mut [f64; 3]) {
        if let Some(tab) = &self.tables[at.slot] {
            let face = at.face.face();
            f[face.axis()] += face.inward() * tab.eval(at.h);
        }
    }
}
