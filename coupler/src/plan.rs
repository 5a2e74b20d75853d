//! The coupling plan derived from a case: who needs which values from whom, at which points,
//! which probe sets each region samples, where each cut point is taken, and what it costs.

use crate::error::{CouplerError, Result};
use crate::reference::{self, CutStations};
use crate::solvers::Solvers;
use proto::case::{Boundary, Case};
use proto::solver::RegionInfo;
use proto::units::UnitMap;
use std::path::PathBuf;

/// Values that one region's side receives from another region's interior.
#[derive(Debug, Clone)]
pub struct Exchange {
    /// Receiving region index.
    pub receiver: usize,
    /// Receiving side (0 left, 1 right, 2 bottom, 3 top).
    pub side: usize,
    /// Source region index.
    pub source: usize,
    /// Probe set in the source that samples these points.
    pub source_set: u32,
    /// Points along the side, case coordinates.
    pub points: Vec<[f64; 2]>,
    /// Outward unit normal of the receiving side.
    pub normal: [f64; 2],
}

impl Exchange {
    /// `receiver.side` label.
    pub fn label(&self, case: &Case) -> String {
        format!(
            "{}.{}",
            case.regions[self.receiver].name,
            proto::case::Region::boundary_name(self.side)
        )
    }
}

/// A zero-overlap interface between regions `a` and `b`.
#[derive(Debug, Clone)]
pub struct InterfacePlan {
    /// First region (lower index).
    pub a: usize,
    /// Its side on the interface.
    pub side_a: usize,
    /// Second region.
    pub b: usize,
    /// Its side.
    pub side_b: usize,
    /// Probe set in `a` on the interface points.
    pub set_a: u32,
    /// Probe set in `b`.
    pub set_b: u32,
    /// Points along the interface, case coordinates.
    pub points: Vec<[f64; 2]>,
    /// Tangential velocity component: 0 (u) for horizontal interfaces, 1 (v) for vertical ones.
    pub tangential: usize,
}

/// Where the points of a cut are taken.
#[derive(Debug, Clone)]
pub struct CutPlan {
    /// Index into `case.cuts`.
    pub cut: usize,
    /// Stations and reference values.
    pub stations: CutStations,
    /// For each point: (region, probe set, index in set).
    pub owner: Vec<(usize, u32, usize)>,
    /// Neighbours of the stations for ∇·v (`divergence_h`).
    pub stencil: Option<StencilPlan>,
}

/// The neighbours (x + h, y), (x − h, y), (x, y + h), (x, y − h) of each station, four per
/// station in that order; `None` where a neighbour lies in no region.
#[derive(Debug, Clone)]
pub struct StencilPlan {
    /// Half-width h (case units).
    pub h: f64,
    /// (region, probe set, index in set) of each neighbour.
    pub owner: Vec<Option<(usize, u32, usize)>>,
}

/// Where the cell centres of a `[[map]]` are taken.
#[derive(Debug, Clone)]
pub struct MapPlan {
    /// Index into `case.maps`.
    pub map: usize,
    /// Cell centres, row by row from the lowest y (case coordinates).
    pub points: Vec<[f64; 2]>,
    /// (region, probe set, index in set), `None` where the centre lies in no region.
    pub owner: Vec<Option<(usize, u32, usize)>>,
}

/// [`assign_points`] for the points that lie in some region; `None` for the others.
fn assign_inside(
    case: &Case,
    regions: &mut [RegionPlan],
    points: &[[f64; 2]],
    what: &str,
) -> Result<Vec<Option<(usize, u32, usize)>>> {
    let inside: Vec<bool> = points
        .iter()
        .map(|&p| case.regions.iter().any(|r| r.contains(p)))
        .collect();
    let kept: Vec<[f64; 2]> = points
        .iter()
        .zip(&inside)
        .filter(|(_, &i)| i)
        .map(|(p, _)| *p)
        .collect();
    let mut owners = assign_points(case, regions, &kept, what)?.into_iter();
    Ok(inside
        .iter()
        .map(|&i| if i { owners.next() } else { None })
        .collect())
}

/// Give each point to the region that holds it most deeply (farthest from its coupled sides),
/// so that overlap points come from where the solution is best; one new probe set per region
/// that gets any. Returns (region, probe set, index in set) per point.
fn assign_points(
    case: &Case,
    regions: &mut [RegionPlan],
    points: &[[f64; 2]],
    what: &str,
) -> Result<Vec<(usize, u32, usize)>> {
    let mut owner_pts: Vec<Vec<[f64; 2]>> = vec![Vec::new(); case.regions.len()];
    let mut owner = Vec::with_capacity(points.len());
    for &p in points {
        let best = case
            .regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.contains(p))
            .max_by(|a, b| {
                a.1.distance_to_coupled(p)
                    .total_cmp(&b.1.distance_to_coupled(p))
            })
            .map(|(i, _)| i)
            .ok_or_else(|| CouplerError::Reference {
                cut: what.to_string(),
                reason: format!("point {p:?} lies in no region"),
            })?;
        owner.push((best, owner_pts[best].len()));
        owner_pts[best].push(p);
    }
    let mut set_of = vec![0u32; case.regions.len()];
    for (ri, pts) in owner_pts.into_iter().enumerate() {
        if !pts.is_empty() {
            set_of[ri] = regions[ri].probe_sets.len() as u32;
            regions[ri].probe_sets.push(pts);
        }
    }
    Ok(owner
        .into_iter()
        .map(|(r, idx)| (r, set_of[r], idx))
        .collect())
}

/// What each region does.
#[derive(Debug, Clone)]
pub struct RegionPlan {
    /// Probe sets (case coordinates); the set id is the index.
    pub probe_sets: Vec<Vec<[f64; 2]>>,
    /// Case → region units.
    pub map: UnitMap,
    /// Executable.
    pub binary: PathBuf,
    /// What the solver said of its region (`validate`).
    pub info: RegionInfo,
    /// Steps per exchange in each phase: τ/dt (as in the paper, τ is the same number in every
    /// region's own time units).
    pub steps: Vec<u64>,
}

/// The whole plan.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Per region.
    pub regions: Vec<RegionPlan>,
    /// Boundary exchanges.
    pub exchanges: Vec<Exchange>,
    /// Zero-overlap interfaces.
    pub interfaces: Vec<InterfacePlan>,
    /// Cuts.
    pub cuts: Vec<CutPlan>,
    /// Field maps.
    pub maps: Vec<MapPlan>,
}

/// Default number of exchange points along a side (or inner edge): one per face and centre of
/// the receiver's grid (2n+1 for n cells along it, the `grid` its solver describes), so that
/// the receiving grid's own positions are sample points; 33 for receivers without a grid.
fn default_points(case: &Case, info: &RegionInfo, receiver: usize, side: usize) -> usize {
    let r = &case.regions[receiver];
    let Some([nx, ny]) = info.grid else {
        return 33;
    };
    let (p0, p1) = r.boundary_segment(side);
    // sides 0, 1 and inner edges 4, 5 are vertical
    let cells = if side % 4 < 2 {
        (p1[1] - p0[1]) / (r.y[1] - r.y[0]) * ny as f64
    } else {
        (p1[0] - p0[0]) / (r.x[1] - r.x[0]) * nx as f64
    };
    2 * (cells.round() as usize).max(1) + 1
}

impl Plan {
    /// Whether region `r` samples particles, as its solver says (`validate`: a fluid state):
    /// its values carry sampling variances and its health is judged.
    pub fn is_particle(&self, r: usize) -> bool {
        self.regions[r].info.is_particle()
    }

    /// Build the plan of a validated case with its regions' `solvers`.
    pub fn new(case: &Case, solvers: &Solvers) -> Result<Plan> {
        if let Some(ph) = case.phases.iter().find(|p| p.tau_pending()) {
            return Err(CouplerError::Usage(format!(
                "phase `{}` sets its tau from target_ev, which `coupler check` and `coupler run` \
                 resolve; this command takes only cases with every tau given",
                ph.name
            )));
        }
        let mut regions = Vec::new();
        for (i, r) in case.regions.iter().enumerate() {
            let map = UnitMap::between(case.units, r.units_or(case.units));
            let steps = case
                .phases
                .iter()
                .map(|ph| (ph.tau / r.dt).round() as u64)
                .collect();
            regions.push(RegionPlan {
                probe_sets: Vec::new(),
                map,
                binary: solvers.binaries[i].clone(),
                info: solvers.info[i].clone(),
                steps,
            });
        }
        let mut exchanges = Vec::new();
        for (ri, r) in case.regions.iter().enumerate() {
            for side in r.boundary_indices() {
                if let Boundary::Coupled { source, points } = r.boundary(side) {
                    let si = case.region_index(source).expect("validated");
                    let n =
                        points.unwrap_or_else(|| default_points(case, &regions[ri].info, ri, side));
                    let (p0, p1) = r.boundary_segment(side);
                    let pts: Vec<[f64; 2]> = (0..n)
                        .map(|k| {
                            let t = k as f64 / (n - 1) as f64;
                            [p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1])]
                        })
                        .collect();
                    let set = regions[si].probe_sets.len() as u32;
                    regions[si].probe_sets.push(pts.clone());
                    let normal = r.boundary_normal(side);
                    exchanges.push(Exchange {
                        receiver: ri,
                        side,
                        source: si,
                        source_set: set,
                        points: pts,
                        normal,
                    });
                }
            }
        }
        for (ri, r) in case.regions.iter().enumerate() {
            if r.replicas > 1 && !solvers.info[ri].is_particle() {
                return Err(CouplerError::Proto(case.invalid(
                    format!("region[{ri}] ({}).replicas", r.name),
                    format!(
                        "replicas average the sampling noise of a particle region, and the solver of region `{}` reports no particle fluid (`validate`, docs/protocol.md §1): its copies would all give the same answer; remove the key",
                        r.name
                    ),
                )));
            }
        }
        let mut interfaces = Vec::new();
        for (ri, r) in case.regions.iter().enumerate() {
            for side in 0..4 {
                if let Boundary::Interface { partner, points } = r.side(proto::Side::ALL[side]) {
                    let pi = case.region_index(partner).expect("validated");
                    if pi < ri {
                        continue; // listed from the other side
                    }
                    // a third-party solver passes the case check; its own answer decides
                    for q in [ri, pi] {
                        if !solvers.info[q].is_particle() {
                            return Err(CouplerError::Proto(case.invalid(
                                format!(
                                    "region[{ri}] ({}).{}.partner",
                                    r.name,
                                    proto::case::SIDES[side]
                                ),
                                format!(
                                    "zero-overlap interfaces join two particle regions, and the solver of region `{}` reports no particle fluid (`validate`, docs/protocol.md §1)",
                                    case.regions[q].name
                                ),
                            )));
                        }
                    }
                    let n = points.unwrap_or(33);
                    let (p0, p1) = r.side_segment(side);
                    let pts: Vec<[f64; 2]> = (0..n)
                        .map(|k| {
                            let t = k as f64 / (n - 1) as f64;
                            [p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1])]
                        })
                        .collect();
                    let set_a = regions[ri].probe_sets.len() as u32;
                    regions[ri].probe_sets.push(pts.clone());
                    let set_b = regions[pi].probe_sets.len() as u32;
                    regions[pi].probe_sets.push(pts.clone());
                    interfaces.push(InterfacePlan {
                        a: ri,
                        side_a: side,
                        b: pi,
                        side_b: side ^ 1,
                        set_a,
                        set_b,
                        points: pts,
                        tangential: if side < 2 { 1 } else { 0 },
                    });
                }
            }
        }
        let mut cuts = Vec::new();
        for (ci, cut) in case.cuts.iter().enumerate() {
            let stations = reference::stations(case, cut)?;
            let owner = assign_points(case, &mut regions, &stations.points, &cut.name)?;
            // ∇·v: the four neighbours (x ± h, y), (x, y ± h) of every station, each taken
            // where it lies deepest, like the stations
            let stencil = match cut.divergence_h {
                Some(h) => {
                    let pts: Vec<[f64; 2]> = stations
                        .points
                        .iter()
                        .flat_map(|p| {
                            [
                                [p[0] + h, p[1]],
                                [p[0] - h, p[1]],
                                [p[0], p[1] + h],
                                [p[0], p[1] - h],
                            ]
                        })
                        .collect();
                    let owner = assign_inside(case, &mut regions, &pts, &cut.name)?;
                    Some(StencilPlan { h, owner })
                }
                None => None,
            };
            cuts.push(CutPlan {
                cut: ci,
                stations,
                owner,
                stencil,
            });
        }
        let mut maps = Vec::new();
        for (mi, m) in case.maps.iter().enumerate() {
            let (dx, dy) = (
                (m.x[1] - m.x[0]) / m.nx as f64,
                (m.y[1] - m.y[0]) / m.ny as f64,
            );
            let points: Vec<[f64; 2]> = (0..m.ny)
                .flat_map(|j| {
                    (0..m.nx).map(move |i| {
                        [
                            m.x[0] + (i as f64 + 0.5) * dx,
                            m.y[0] + (j as f64 + 0.5) * dy,
                        ]
                    })
                })
                .collect();
            let owner = assign_inside(case, &mut regions, &points, &m.name)?;
            maps.push(MapPlan {
                map: mi,
                points,
                owner,
            });
        }
        Ok(Plan {
            regions,
            exchanges,
            interfaces,
            cuts,
            maps,
        })
    }

    /// Human-readable plan for `coupler check`.
    pub fn describe(&self, case: &Case) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "case `{}` (version {}): {}",
            case.name,
            case.version,
            case.description.trim()
        );
        let _ = writeln!(
            s,
            "schedule: {:?}, order {}",
            case.schedule.mode,
            case.schedule.order.join(" → ")
        );
        for (i, r) in case.regions.iter().enumerate() {
            let p = &self.regions[i];
            let size = if r.replicas > 1 {
                format!("{} × {} replicas", p.info.summary, r.replicas)
            } else {
                p.info.summary.clone()
            };
            let _ = writeln!(
                s,
                "region {:<10} {:<4} x∈[{}, {}] y∈[{}, {}] dt {}  {}  binary {}",
                r.name,
                r.solver.as_str(),
                r.x[0],
                r.x[1],
                r.y[0],
                r.y[1],
                r.dt,
                size,
                p.binary.display()
            );
            let sides: Vec<String> = r
                .boundary_indices()
                .into_iter()
                .map(|k| {
                    let name = proto::case::Region::boundary_name(k);
                    match r.boundary(k) {
                        Boundary::Periodic => format!("{name} periodic"),
                        Boundary::Wall { velocity } => format!("{name} wall {velocity:?}"),
                        Boundary::Coupled { source, .. } => format!("{name} ← {source}"),
                        Boundary::Interface { partner, .. } => {
                            format!("{name} | {partner} (zero-overlap interface)")
                        }
                    }
                })
                .collect();
            let _ = writeln!(s, "    {}", sides.join(", "));
            // what the solver models and why (its validate answer; a continuum without a list
            // says nothing, a particle solver that does not send one is "not stated")
            match &p.info.models {
                Some(models) => {
                    for (k, m) in models.iter().enumerate() {
                        let head = if k == 0 { "models:" } else { "       " };
                        let _ = writeln!(s, "    {head} {m}");
                    }
                }
                None if p.info.is_particle() => {
                    let _ = writeln!(s, "    models: not stated");
                }
                None => {}
            }
        }
        for (pi, ph) in case.phases.iter().enumerate() {
            let steps: Vec<String> = case
                .regions
                .iter()
                .zip(&self.regions)
                .map(|(r, p)| format!("{} {}", r.name, p.steps[pi]))
                .collect();
            let cost: f64 = case
                .regions
                .iter()
                .zip(&self.regions)
                .map(|(r, p)| {
                    p.info.work_per_step.unwrap_or(0.0) * p.steps[pi] as f64 * r.replicas as f64
                })
                .sum();
            let _ = writeln!(
                s,
                "phase {:<12} τ = {}, ≤ {} iterations ({:?}, tol {}), steps per exchange: {}; ≈ {:.2e} cell- or particle-steps per iteration",
                ph.name,
                ph.tau,
                ph.max_iterations,
                ph.until,
                ph.tolerance,
                steps.join(", "),
                cost
            );
        }
        for e in &self.exchanges {
            let _ = writeln!(
                s,
                "exchange {} ← {} ({} points)",
                e.label(case),
                case.regions[e.source].name,
                e.points.len()
            );
        }
        for i in &self.interfaces {
            let _ = writeln!(
                s,
                "interface {} ({} points, gain β = {})",
                i.label(case),
                i.points.len(),
                case.schedule.interface_gain
            );
        }
        for c in &self.cuts {
            let cut = &case.cuts[c.cut];
            let _ = writeln!(
                s,
                "cut {} {:?} → {:?}: {} points, reference {}",
                cut.name,
                cut.from,
                cut.to,
                c.stations.points.len(),
                c.stations.label
            );
        }
        s
    }
}

impl Plan {
    /// Correlation factor 2τ_v/δt of Eq. (2) of region `r` (1 when its solver states no τ_v).
    pub fn correlation_factor(&self, case: &Case, r: usize) -> f64 {
        crate::statistics::correlation_factor(
            self.regions[r].info.autocorrelation_time,
            case.regions[r].dt,
        )
    }
}
