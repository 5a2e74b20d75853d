//! A region's `solver`: a name. The known short names (`ns`, `dpd`, `md`) map to this
//! workspace's binaries; any other name is a third-party solver whose executable the region
//! gives with `binary = "..."`.

use serde::{Deserialize, Serialize};

/// The models this workspace ships a binary for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// Incompressible Navier–Stokes (`ns-solver`).
    Ns,
    /// Dissipative particle dynamics (`dpd-solver`).
    Dpd,
    /// Molecular dynamics (`md-solver`).
    Md,
}

impl SolverKind {
    /// Every known model.
    pub const ALL: [SolverKind; 3] = [SolverKind::Ns, SolverKind::Dpd, SolverKind::Md];
    /// Default executable name.
    pub fn default_binary(self) -> &'static str {
        match self {
            SolverKind::Ns => "ns-solver",
            SolverKind::Dpd => "dpd-solver",
            SolverKind::Md => "md-solver",
        }
    }
    /// Lower-case name as written in case files.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverKind::Ns => "ns",
            SolverKind::Dpd => "dpd",
            SolverKind::Md => "md",
        }
    }
    /// Whether the region samples particles (noisy values with variances).
    pub fn is_particle(self) -> bool {
        !matches!(self, SolverKind::Ns)
    }
    /// The known model of a case-file name.
    pub fn from_name(name: &str) -> Option<SolverKind> {
        SolverKind::ALL.into_iter().find(|k| k.as_str() == name)
    }
}

/// The `solver` of a region as written in the case file.
#[derive(Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SolverName(String);

impl SolverName {
    /// A name as written in a case file.
    pub fn new(name: impl Into<String>) -> SolverName {
        SolverName(name.into())
    }
    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
    /// The known model of this name; `None` for a third-party solver.
    pub fn known(&self) -> Option<SolverKind> {
        SolverKind::from_name(&self.0)
    }
    /// Executable of a known model; `None` for a third-party solver (its region names one).
    pub fn default_binary(&self) -> Option<&'static str> {
        self.known().map(SolverKind::default_binary)
    }
    /// Whether the region is one of the workspace's particle models (dpd, md). For a
    /// third-party solver this is false; what its region is comes from its `validate` answer
    /// (`RegionInfo::is_particle`).
    pub fn is_particle(&self) -> bool {
        self.known().is_some_and(SolverKind::is_particle)
    }
}

impl From<SolverKind> for SolverName {
    fn from(k: SolverKind) -> SolverName {
        SolverName(k.as_str().into())
    }
}

impl PartialEq<SolverKind> for SolverName {
    fn eq(&self, k: &SolverKind) -> bool {
        self.0 == k.as_str()
    }
}

impl std::fmt::Display for SolverName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The bare name, as `Debug` of [`SolverKind`] lower-cased gave it.
impl std::fmt::Debug for SolverName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The known names map to their models and binaries; any other name is third-party, a
    /// continuum without a default binary; `Debug` prints the bare name as the lower-cased
    /// `SolverKind` did (plots and logs unchanged).
    #[test]
    fn known_and_third_party_names() {
        for k in SolverKind::ALL {
            let n = SolverName::from(k);
            assert_eq!(n.known(), Some(k));
            assert_eq!(n, k);
            assert_eq!(n.default_binary(), Some(k.default_binary()));
            assert_eq!(n.is_particle(), k.is_particle());
            assert_eq!(format!("{n:?}"), format!("{k:?}").to_lowercase());
        }
        let t = SolverName::new("lbm");
        assert_eq!(
            (t.known(), t.default_binary(), t.is_particle()),
            (None, None, false)
        );
        assert_ne!(t, SolverKind::Ns);
    }
}
