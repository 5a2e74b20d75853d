//! Final sampling of a run: every cut and map point from the region that owns it (case units,
//! with its standard errors, Eqs. 1–2), and the slow Schwarz mode's share of the averaged
//! result ([`crate::slow_mode`]).

use super::Session;
use crate::error::{CouplerError, Result};
use crate::output::{self, CutResult, MapResult};
use proto::case::BoundaryValues;

impl Session<'_> {
    /// The slow Schwarz mode behind the last averaging phase ([`crate::slow_mode`]): its sd
    /// before the phase, its relaxation time (the windows fitted to the start-up × the
    /// exchange interval of the phase before, where that history was recorded) and what the
    /// phase's average keeps of it. None without an averaging phase or a particle-sampled
    /// exchange.
    pub(super) fn slow_mode_estimate(
        &self,
        phases: &[output::PhaseReport],
    ) -> Option<SlowModeEstimate> {
        let case = self.case;
        let last = case.phases.iter().rposition(|p| p.average)?;
        let (sd, windows) = self.stats.slow_mode(self.plan)?;
        let time = windows
            .zip(last.checked_sub(1))
            .map(|(w, p)| w * case.phases[p].tau);
        let t_avg = phases.get(last).map_or(0.0, |p| p.iterations as f64) * case.phases[last].tau;
        let se = match (case.phases[last].boundary_values(), time) {
            (BoundaryValues::Window, Some(t)) if t_avg > 0.0 => {
                sd * crate::slow_mode::averaged_fraction(t / t_avg)
            }
            _ => sd,
        };
        Some(SlowModeEstimate { sd, time, se })
    }

    /// The value a region reports at point `idx` of probe set `set`, in case units.
    fn point_value(&self, r: usize, set: u32, idx: usize, what: &str) -> Result<Sampled> {
        let map = self.plan.regions[r].map;
        let missing = |reason: &str| CouplerError::Reference {
            cut: what.to_string(),
            reason: format!("region `{}` {reason}", self.case.regions[r].name),
        };
        let msg = self.t.latest[r][set as usize]
            .as_ref()
            .ok_or_else(|| missing("sent no samples for it"))?;
        let s = msg
            .records
            .get(idx)
            .ok_or_else(|| missing("sent too few samples"))?;
        // a continuum region that followed window boundary values: its mean over the
        // averaging phase (None otherwise)
        let (u, v) = match self.series.continuum_mean(r, set as usize, idx) {
            Some([u, v]) => (u, v),
            None => (s.u, s.v),
        };
        Ok(Sampled {
            u: u / map.velocity,
            v: v / map.velocity,
            se: crate::statistics::standard_error(s, self.plan.correlation_factor(self.case, r))
                .map(|e| e[0].max(e[1]) / map.velocity),
            density: (s.count > 0.0).then(|| s.density * map.length.powi(3)),
            averaged: crate::statistics::averaged_error(&self.series.point(r, set as usize, idx))
                .map(|a| crate::statistics::AveragedError {
                    density: a.density.map(|d| d * map.length.powi(3)),
                    window: a.window.map(|w| w / map.velocity),
                    batch: a.batch.map(|b| b / map.velocity),
                    ..a
                }),
        })
    }

    /// The cell a particle region averages over for its value at `p`: its `sample_cell`
    /// centred on `p`, clipped to the region (case coordinates; None for a continuum region).
    fn sample_cell(&self, r: usize, p: [f64; 2]) -> Option<[[f64; 2]; 2]> {
        let rp = &self.plan.regions[r];
        let c = rp.info.sample_cell?;
        let reg = &self.case.regions[r];
        let ext = [reg.x, reg.y];
        let half = |i: usize| 0.5 * c[i] / rp.map.length;
        let lo = [0, 1].map(|i| (p[i] - half(i)).max(ext[i][0]));
        let hi = [0, 1].map(|i| (p[i] + half(i)).min(ext[i][1]));
        Some([lo, hi])
    }

    pub(super) fn collect_cuts(&self) -> Result<Vec<CutResult>> {
        let mut out = Vec::new();
        for cp in &self.plan.cuts {
            let cut = &self.case.cuts[cp.cut];
            let mut res = CutResult::new(cut, &cp.stations);
            for (k, &(r, set, idx)) in cp.owner.iter().enumerate() {
                let p = self.point_value(r, set, idx, &cut.name)?;
                res.u[k] = p.u;
                res.v[k] = p.v;
                res.se[k] = p.se;
                res.density[k] = p.density;
                res.averaged[k] = p.averaged;
                res.region[k] = r;
                res.cell[k] = self.sample_cell(r, cp.stations.points[k]);
            }
            if let Some(st) = &cp.stencil {
                let mut nb = Vec::with_capacity(st.owner.len());
                for o in &st.owner {
                    nb.push(match *o {
                        Some((r, set, idx)) => {
                            let p = self.point_value(r, set, idx, &cut.name)?;
                            Some([p.u, p.v])
                        }
                        None => None,
                    });
                }
                res.divergence = Some(output::divergence(&nb, st.h));
            }
            res.compute_errors(self.case.velocity_scale);
            out.push(res);
        }
        Ok(out)
    }

    pub(super) fn collect_maps(&self) -> Result<Vec<MapResult>> {
        let mut out = Vec::new();
        for mp in &self.plan.maps {
            let m = &self.case.maps[mp.map];
            let mut res = MapResult::new(m, &mp.points);
            for (k, o) in mp.owner.iter().enumerate() {
                if let Some((r, set, idx)) = *o {
                    let p = self.point_value(r, set, idx, &m.name)?;
                    res.u[k] = Some(p.u);
                    res.v[k] = Some(p.v);
                    res.density[k] = p.density;
                    res.region[k] = Some(r);
                }
            }
            out.push(res);
        }
        Ok(out)
    }
}

/// [`Session::slow_mode_estimate`], case units.
#[derive(Debug, Clone, Copy)]
pub(super) struct SlowModeEstimate {
    /// sd of the mode before averaging
    pub(super) sd: f64,
    /// relaxation time τ_s
    pub(super) time: Option<f64>,
    /// what the average keeps of it
    pub(super) se: f64,
}

/// One sampled point in case units (see [`Session::point_value`]).
struct Sampled {
    u: f64,
    v: f64,
    se: Option<f64>,
    density: Option<f64>,
    averaged: Option<crate::statistics::AveragedError>,
}
