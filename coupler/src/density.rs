//! Number density relative to the bulk of the region that sampled it. Regions in their own
//! units (Eq. 13) hold different densities per case volume (n_case = n_region · (L_r/L_case)³
//! per unit depth, e.g. the Table 2 MD and DPD fluids), so each point is divided by the bulk of
//! its own region: the mean of that region's points along a cut, the median over a map (robust
//! to the accumulation in a corner that the map is drawn to show).

/// How a region's bulk density is taken from its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bulk {
    /// Mean of the region's points.
    Mean,
    /// Median of the region's points.
    Median,
}

/// Each region's bulk density (by region index, regions without particle-sampled points
/// absent) and every point's density relative to its region's bulk.
pub fn relative(
    density: &[Option<f64>],
    region: &[Option<usize>],
    bulk: Bulk,
) -> (Vec<(usize, f64)>, Vec<Option<f64>>) {
    let mut by_region: std::collections::BTreeMap<usize, Vec<f64>> = Default::default();
    for (d, r) in density.iter().zip(region) {
        if let (Some(d), Some(r)) = (d, r) {
            by_region.entry(*r).or_default().push(*d);
        }
    }
    let bulks: Vec<(usize, f64)> = by_region
        .into_iter()
        .map(|(r, mut v)| {
            let b = match bulk {
                Bulk::Mean => v.iter().sum::<f64>() / v.len() as f64,
                Bulk::Median => {
                    v.sort_by(f64::total_cmp);
                    let n = v.len();
                    if n % 2 == 1 {
                        v[n / 2]
                    } else {
                        0.5 * (v[n / 2 - 1] + v[n / 2])
                    }
                }
            };
            (r, b)
        })
        .collect();
    let of = |r: usize| bulks.iter().find(|(q, _)| *q == r).map(|(_, b)| *b);
    let rel = density
        .iter()
        .zip(region)
        .map(|(d, r)| match (d, r) {
            (Some(d), Some(r)) => of(*r).filter(|b| *b > 0.0).map(|b| d / b),
            _ => None,
        })
        .collect();
    (bulks, rel)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two regions at 600 and 192 per case volume (Table 2 MD and DPD in the immiscible
    /// cavity's case units): each point relative to its own region, not to the mixture.
    #[test]
    fn each_region_against_its_own_bulk() {
        let d = [Some(600.0), Some(630.0), Some(192.0), Some(200.0), None];
        let r = [Some(0), Some(0), Some(1), Some(1), Some(2)];
        let (bulks, rel) = relative(&d, &r, Bulk::Mean);
        assert_eq!(bulks, vec![(0, 615.0), (1, 196.0)]);
        assert!((rel[0].unwrap() - 600.0 / 615.0).abs() < 1e-15);
        assert!((rel[3].unwrap() - 200.0 / 196.0).abs() < 1e-15);
        assert!(rel[4].is_none());
        let (bulks, _) = relative(&d[..3], &r[..3], Bulk::Median);
        assert_eq!(bulks, vec![(0, 615.0), (1, 192.0)]);
    }
}
