//! Body forces per particle as a function of position in the x–y plane.

use std::sync::Arc;

/// External force on every particle (unit mass, so also an acceleration).
#[derive(Clone, Default)]
pub enum BodyForce {
    #[default]
    None,
    /// The same force everywhere.
    Uniform([f64; 3]),
    /// +g along `force_axis` where the `split_axis` coordinate is below `split`, -g above
    /// (periodic reverse-Poiseuille flow of Backer et al. 2005).
    ReversePoiseuille {
        g: f64,
        force_axis: usize,
        split_axis: usize,
        split: f64,
    },
    /// Arbitrary field of (x, y) returning (f_x, f_y).
    Field(Arc<dyn Fn(f64, f64) -> [f64; 2] + Send + Sync>),
}

impl std::fmt::Debug for BodyForce {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BodyForce::None => write!(f, "None"),
            BodyForce::Uniform(g) => write!(f, "Uniform({g:?})"),
            BodyForce::ReversePoiseuille {
                g,
                force_axis,
                split_axis,
                split,
            } => write!(
                f,
                "ReversePoiseuille(g={g}, force_axis={force_axis}, split_axis={split_axis}, split={split})"
            ),
            BodyForce::Field(_) => write!(f, "Field(..)"),
        }
    }
}

impl BodyForce {
    /// Force at a position.
    #[inline]
    pub fn at(&self, pos: [f64; 3]) -> [f64; 3] {
        match self {
            BodyForce::None => [0.0; 3],
            BodyForce::Uniform(g) => *g,
            BodyForce::ReversePoiseuille {
                g,
                force_axis,
                split_axis,
                split,
            } => {
                let mut f = [0.0; 3];
                f[*force_axis] = if pos[*split_axis] < *split { *g } else { -*g };
                f
            }
            BodyForce::Field(func) => {
                let v = func(pos[0], pos[1]);
                [v[0], v[1], 0.0]
            }
        }
    }

    pub fn is_none(&self) -> bool {
        matches!(self, BodyForce::None)
    }
}
