//! Schwarz update stage: pure functions over boundary values (case units, [u, v] per point)
//! that turn the source regions' samples into the values a receiver is sent: unit maps
//! (Eq. 13, `proto::units::UnitMap`), under-relaxation, the Aitken ω of the lagged exchanges
//! ([`crate::acceleration`]) and the wire records in the receiver's units.

use crate::acceleration::{rms, NOISE_MARGIN};
use crate::error::{CouplerError, Result};
use crate::plan::Plan;
use crate::window_series::WindowSeries;
use proto::case::{Case, Mode};
use proto::channel::SampleMessage;
use proto::payload::{PointValue, SampleRecord};
use proto::units::UnitMap;

/// Records in case units: velocities divided by the source region's velocity factor.
pub fn to_case_units(records: &[SampleRecord], velocity: f64) -> Vec<[f64; 2]> {
    records
        .iter()
        .map(|s| [s.u / velocity, s.v / velocity])
        .collect()
}

/// Under-relaxation g ← (1 − ω) g_old + ω g_sampled; the sampled values themselves without
/// `old` (the first exchange).
pub fn relax(old: Option<&[[f64; 2]]>, sampled: Vec<[f64; 2]>, omega: f64) -> Vec<[f64; 2]> {
    match old {
        None => sampled,
        Some(old) => old
            .iter()
            .zip(&sampled)
            .map(|(o, s)| {
                [
                    (1.0 - omega) * o[0] + omega * s[0],
                    (1.0 - omega) * o[1] + omega * s[1],
                ]
            })
            .collect(),
    }
}

/// Points (case units) with values `vals` (case units, scaled by `scale`) as wire records in
/// the units of `map`.
pub fn to_region(
    points: &[[f64; 2]],
    vals: &[[f64; 2]],
    scale: f64,
    map: UnitMap,
) -> Vec<PointValue> {
    points
        .iter()
        .zip(vals)
        .map(|(p, v)| PointValue {
            x: p[0] * map.length,
            y: p[1] * map.length,
            u: scale * v[0],
            v: scale * v[1],
        })
        .collect()
}

/// Probe-set points (case units) as wire records in the units of `map`, values zero.
pub fn probe_points(points: &[[f64; 2]], map: UnitMap) -> Vec<PointValue> {
    points
        .iter()
        .map(|q| PointValue {
            x: q[0] * map.length,
            y: q[1] * map.length,
            u: 0.0,
            v: 0.0,
        })
        .collect()
}

/// Whether exchange `e`'s source advances after its receiver in a sweep (all exchanges when
/// the regions advance concurrently): the values one sweep hands to the next.
pub fn lagged(case: &Case, plan: &Plan, e: usize) -> bool {
    let x = &plan.exchanges[e];
    match case.schedule.mode {
        Mode::Concurrent => true,
        Mode::Sequential => {
            let pos = |r: usize| {
                case.schedule
                    .order
                    .iter()
                    .position(|n| *n == case.regions[r].name)
            };
            pos(x.source) > pos(x.receiver)
        }
    }
}

/// The source's latest values at exchange `e`'s points, case units (with `windows`, a
/// particle source's last window alone instead of its running average).
pub fn sampled(
    case: &Case,
    plan: &Plan,
    latest: &[Vec<Option<SampleMessage>>],
    series: &WindowSeries,
    e: usize,
    windows: bool,
) -> Result<Vec<[f64; 2]>> {
    let x = &plan.exchanges[e];
    let src_map = plan.regions[x.source].map;
    let msg = latest[x.source][x.source_set as usize]
        .as_ref()
        .ok_or_else(|| {
            CouplerError::Proto(proto::ProtoError::Protocol(format!(
                "no samples yet from `{}` for {}",
                case.regions[x.source].name,
                x.label(case)
            )))
        })?;
    if msg.records.len() != x.points.len() {
        return Err(CouplerError::Proto(proto::ProtoError::Protocol(format!(
            "`{}` sent {} samples for {}, expected {}",
            case.regions[x.source].name,
            msg.records.len(),
            x.label(case),
            x.points.len()
        ))));
    }
    let records = if windows {
        series
            .last_window(x.source, x.source_set as usize)
            .unwrap_or(&msg.records)
    } else {
        &msg.records
    };
    Ok(to_case_units(records, src_map.velocity))
}

/// The sweep residual r = H(g) − g of the lagged exchanges that have values (`pairs`: their
/// current and newly sampled values), components concatenated.
pub fn sweep_residual<'v>(
    pairs: impl IntoIterator<Item = (&'v [[f64; 2]], Vec<[f64; 2]>)>,
) -> Vec<f64> {
    let mut r = Vec::new();
    for (old, new) in pairs {
        for (o, n) in old.iter().zip(new) {
            r.push(n[0] - o[0]);
            r.push(n[1] - o[1]);
        }
    }
    r
}

/// Whether a sweep's acceleration acts on its residual `r`: while RMS(r)/U exceeds
/// [`NOISE_MARGIN`] × the previous exchange's noise/U (`last_noise`; always when that is zero);
/// else plain relaxation ([`crate::acceleration`]).
pub fn acceleration_active(r: &[f64], velocity_scale: f64, last_noise: f64) -> bool {
    let u = velocity_scale.abs().max(f64::MIN_POSITIVE);
    !r.is_empty() && (last_noise == 0.0 || rms(r) / u > NOISE_MARGIN * last_noise)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxation_blends_old_and_sampled_values() {
        let s = vec![[1.0, -2.0], [4.0, 0.0]];
        assert_eq!(relax(None, s.clone(), 0.5), s, "first exchange: as sampled");
        let old = [[0.0, 2.0], [2.0, 8.0]];
        // ω = 0.5, exact in binary floating point
        assert_eq!(
            relax(Some(&old), s.clone(), 0.5),
            vec![[0.5, 0.0], [3.0, 4.0]]
        );
        assert_eq!(relax(Some(&old), s.clone(), 1.0), s, "ω = 1: no memory");
    }

    #[test]
    fn unit_maps_scale_points_and_values() {
        let map = UnitMap {
            length: 2.0,
            velocity: 4.0,
        };
        let w = to_region(&[[1.0, 3.0]], &[[0.5, -0.25]], map.velocity, map);
        assert_eq!((w[0].x, w[0].y, w[0].u, w[0].v), (2.0, 6.0, 2.0, -1.0));
        let rec = SampleRecord {
            u: 2.0,
            v: -1.0,
            ..Default::default()
        };
        assert_eq!(to_case_units(&[rec], map.velocity), vec![[0.5, -0.25]]);
        let p = probe_points(&[[1.0, 3.0]], map);
        assert_eq!((p[0].x, p[0].y, p[0].u, p[0].v), (2.0, 6.0, 0.0, 0.0));
    }

    #[test]
    fn the_sweep_residual_concatenates_components() {
        let old = [[1.0, 1.0], [0.0, 0.0]];
        let r = sweep_residual([(&old[..], vec![[2.0, 0.0], [0.5, -0.5]])]);
        assert_eq!(r, vec![1.0, -1.0, 0.5, -0.5]);
        // no residual: plain relaxation; a residual at the noise: plain relaxation
        assert!(!acceleration_active(&[], 1.0, 0.0));
        assert!(acceleration_active(&[1e-3], 1.0, 0.0), "no noise measured");
        assert!(
            !acceleration_active(&[1e-3], 1.0, 1e-3),
            "within 10 × the noise"
        );
        assert!(acceleration_active(&[1e-1], 1.0, 1e-3));
    }
}
