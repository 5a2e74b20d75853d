//! The registered boundary models: one enum variant per [`BoundaryModel`] implementation, so
//! that the hooks, the per-particle external force above all, are dispatched by a `match`
//! (static calls) instead of a virtual call. A region builds every registered model that its
//! faces use, in registration order; hooks run in that order (reflection before exits, the
//! adaptive shear force before the pressure force, face by face).

use crate::boundary::FaceBoundary;
use crate::fix::{BoundaryModel, Crossing, EndOfStep, Near, PreForce, Setup};
use crate::simbox::SimBox;

/// A registered model type: how to find it among a region's models.
pub trait Registered: BoundaryModel + Sized {
    fn of(m: &Model) -> Option<&Self>;
    fn of_mut(m: &mut Model) -> Option<&mut Self>;
}

macro_rules! register {
    ($($(#[$doc:meta])* $variant:ident($ty:ty)),+ $(,)?) => {
        /// One of the registered boundary models.
        pub enum Model {
            $($(#[$doc])* $variant($ty)),+
        }

        impl Model {
            /// Every registered model the faces of `setup` use, in registration order.
            pub fn build_all(setup: &Setup) -> Vec<Model> {
                let mut models = Vec::new();
                $(
                    if let Some(m) = <$ty as BoundaryModel>::build(setup) {
                        models.push(Model::$variant(m));
                    }
                )+
                models
            }

            /// Name of the model (checkpoints).
            pub fn name(&self) -> &'static str {
                match self {
                    $(Model::$variant(_) => stringify!($variant)),+
                }
            }

            /// The model's label and the face slots it acts at ([`BoundaryModel::describe`]).
            pub fn describe(&self, faces: &[FaceBoundary]) -> (&'static str, Vec<bool>) {
                match self {
                    $(Model::$variant(m) => m.describe(faces)),+
                }
            }

            #[inline]
            pub fn post_drift(&self, face: &FaceBoundary, bx: &SimBox, c: &mut Crossing) {
                match self {
                    $(Model::$variant(m) => m.post_drift(face, bx, c)),+
                }
            }

            pub fn pre_force(&mut self, ctx: &mut PreForce<'_>) {
                match self {
                    $(Model::$variant(m) => m.pre_force(ctx)),+
                }
            }

            #[inline]
            pub fn external_force(&self, at: &Near<'_>, f: &mut [f64; 3]) {
                match self {
                    $(Model::$variant(m) => m.external_force(at, f)),+
                }
            }

            pub fn end_of_step(&mut self, ctx: &EndOfStep<'_>) {
                match self {
                    $(Model::$variant(m) => m.end_of_step(ctx)),+
                }
            }

            pub fn reset_window(&mut self) {
                match self {
                    $(Model::$variant(m) => m.reset_window()),+
                }
            }

            pub fn save_state(&self) -> Result<Vec<u8>, String> {
                match self {
                    $(Model::$variant(m) => m.save_state()),+
                }
            }

            pub fn restore_state(&mut self, state: &[u8]) -> Result<(), String> {
                match self {
                    $(Model::$variant(m) => m.restore_state(state)),+
                }
            }
        }

        $(
            impl Registered for $ty {
                fn of(m: &Model) -> Option<&Self> {
                    #[allow(unreachable_patterns)]
                    match m {
                        Model::$variant(x) => Some(x),
                        _ => None,
                    }
                }
                fn of_mut(m: &mut Model) -> Option<&mut Self> {
                    #[allow(unreachable_patterns)]
                    match m {
                        Model::$variant(x) => Some(x),
                        _ => None,
                    }
                }
            }
        )+
    };
}

// The registration point: one line per model, in hook order.
register! {
    /// Specular reflection, Eq. (6).
    Reflection(crate::fix_reflection::Reflection),
    /// Adaptive shear force, Eq. (5).
    AdaptiveShear(crate::fix_adaptive_shear::AdaptiveShearForce),
    /// Boundary pressure force, Eq. (7).
    PressureForce(crate::fix_pressure::PressureForce),
    /// Insertion and deletion from the normal flux.
    Insertion(crate::fix_insertion::Insertion),
}

/// Sum of the models' external forces on a particle at `pos`, added to `f`: face by face
/// (slot order), within r_c of the face, every model in registration order.
#[inline]
pub fn external_force(
    models: &[Model],
    faces: &[FaceBoundary],
    bx: &SimBox,
    rc: f64,
    pos: [f64; 3],
    f: &mut [f64; 3],
) {
    for (slot, face) in faces.iter().enumerate() {
        let h = face.face().distance(bx, pos[face.face().axis()]);
        if h >= rc {
            continue;
        }
        let at = Near { slot, face, h, pos };
        for m in models {
            m.external_force(&at, f);
        }
    }
}
