//! Run-time health of a particle region (docs/health.md), measured once per exchange from the
//! SoA arrays and the sampling grid: the kinetic temperature, the block density extremes and
//! the insertion balance. Nothing here runs inside the time step.

use crate::insertion::FluxBalance;
use crate::sampling::SampleGrid;
use crate::storage::Particles;
use proto::payload::{Health, HEALTH_PRESENT};

/// Time (region units) the block densities are averaged over before they are reported.
pub use proto::payload::HEALTH_DENSITY_TIME as DENSITY_AVERAGE_TIME;
/// Edge of a density block in x and y (region length units; about one cutoff r_c).
pub const DENSITY_BLOCK: f64 = 1.0;

/// Health measurement of one region; all buffers are sized when it is built.
#[derive(Clone, Debug)]
pub struct HealthMonitor {
    /// Per sampling-grid bin: Σ v_x, Σ v_y, Σ v_z, particles (scratch of one snapshot).
    bins: Vec<[f64; 4]>,
    /// Grid bins per density block along x and y.
    block: [usize; 2],
    /// Density blocks along x and y.
    nblock: [usize; 2],
    /// Grid bins along x and y.
    ngrid: [usize; 2],
    /// Volume of one grid bin.
    bin_volume: f64,
    /// Particle samples per block since `acc_steps` began.
    acc: Vec<f64>,
    acc_steps: u64,
    /// Samples of the current window already added to `acc`.
    seen: Vec<f64>,
    seen_steps: u64,
    /// Steps after which a block average is complete (`DENSITY_AVERAGE_TIME` / dt).
    horizon: u64,
    /// The last complete block average's extremes.
    last: Option<Extremes>,
    /// Lower corner of the grid and the size of a grid bin (the box's coordinates).
    lo: [f64; 2],
    d: [f64; 2],
    kbt: f64,
}

/// Smallest and largest block density, where (block centres) and over how many steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Extremes {
    min: f64,
    min_at: [f64; 2],
    max: f64,
    max_at: [f64; 2],
    steps: u64,
}

impl HealthMonitor {
    /// A monitor for the sampling grid `grid` of a fluid at `kbt`, stepped with `dt`.
    pub fn new(grid: &SampleGrid, kbt: f64, dt: f64) -> Self {
        let block = [0, 1].map(|k| ((DENSITY_BLOCK / grid.d[k]).round() as usize).max(1));
        let nblock = [0, 1].map(|k| grid.n[k].div_ceil(block[k]));
        let nb = nblock[0] * nblock[1];
        HealthMonitor {
            bins: vec![[0.0; 4]; grid.bins()],
            block,
            nblock,
            ngrid: grid.n,
            bin_volume: grid.d[0] * grid.d[1] * grid.depth,
            acc: vec![0.0; nb],
            acc_steps: 0,
            seen: vec![0.0; nb],
            seen_steps: 0,
            horizon: ((DENSITY_AVERAGE_TIME / dt).ceil() as u64).max(1),
            last: None,
            lo: grid.lo,
            d: grid.d,
            kbt,
        }
    }

    /// The sampling grid was reset: its counts start from zero.
    pub fn new_window(&mut self) {
        self.seen.iter_mut().for_each(|s| *s = 0.0);
        self.seen_steps = 0;
    }

    /// Health now. Temperature: k_BT = Σ_i |v_i − v̄_b(i)|² / (3 (N − B)), v̄_b the mean
    /// velocity (all three components) of the particles in sampling bin b at this instant, B
    /// the occupied bins (unit mass; an unbiased estimate for a flow uniform within a bin).
    /// Block densities: particle samples of the grid bins of each block of about
    /// [`DENSITY_BLOCK`]² × depth, over the last complete [`DENSITY_AVERAGE_TIME`] (the
    /// running one before the first completes).
    pub fn measure(
        &mut self,
        p: &Particles,
        grid: &SampleGrid,
        flux: &FluxBalance,
        initial_particles: u64,
        volume: f64,
    ) -> Health {
        self.bins.iter_mut().for_each(|b| *b = [0.0; 4]);
        let mut sum2 = 0.0;
        let mut nonfinite = 0u64;
        let mut n = 0.0;
        for i in 0..p.len() {
            let (x, y, z) = (p.x[i], p.y[i], p.z[i]);
            let (vx, vy, vz) = (p.vx[i], p.vy[i], p.vz[i]);
            let finite = [x, y, z, vx, vy, vz].iter().all(|c| c.is_finite());
            if !finite {
                nonfinite += 1;
                continue;
            }
            let b = &mut self.bins[grid.bin_of(x, y)];
            b[0] += vx;
            b[1] += vy;
            b[2] += vz;
            b[3] += 1.0;
            sum2 += vx * vx + vy * vy + vz * vz;
            n += 1.0;
        }
        let mut mean2 = 0.0;
        let mut occupied = 0.0;
        for b in &self.bins {
            if b[3] > 0.0 {
                mean2 += (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]) / b[3];
                occupied += 1.0;
            }
        }
        let dof = 3.0 * (n - occupied);
        let temperature = if dof > 0.0 { (sum2 - mean2) / dof } else { 0.0 };
        let e = self.block_densities(grid);
        Health {
            flags: HEALTH_PRESENT,
            blocks: self.acc.len() as u32,
            temperature,
            dof,
            temperature_target: self.kbt,
            energy_drift: 0.0,
            density_mean: if volume > 0.0 {
                p.len() as f64 / volume
            } else {
                0.0
            },
            density_max: e.max,
            density_min: e.min,
            density_steps: e.steps,
            inserted: flux.inserted,
            deleted: flux.deleted,
            initial_particles,
            nonfinite,
            failed_insertions: flux.failed,
            density_max_at: e.max_at,
            density_min_at: e.min_at,
        }
    }

    /// Add the grid's new samples to the block averages; the extremes of the last complete
    /// average, or of the running one before the first completes.
    fn block_densities(&mut self, grid: &SampleGrid) -> Extremes {
        let [bx, by] = self.block;
        for ib in 0..self.nblock[0] {
            for jb in 0..self.nblock[1] {
                let mut c = 0.0;
                for ix in ib * bx..((ib + 1) * bx).min(self.ngrid[0]) {
                    for iy in jb * by..((jb + 1) * by).min(self.ngrid[1]) {
                        c += grid.bin_count(ix, iy);
                    }
                }
                let k = ib * self.nblock[1] + jb;
                self.acc[k] += c - self.seen[k];
                self.seen[k] = c;
            }
        }
        self.acc_steps += grid.steps.saturating_sub(self.seen_steps);
        self.seen_steps = grid.steps;
        let current = self.extremes();
        if self.acc_steps >= self.horizon {
            self.last = Some(current);
            self.acc.iter_mut().for_each(|a| *a = 0.0);
            self.acc_steps = 0;
        }
        self.last.unwrap_or(current)
    }

    /// Extremes of the running block averages.
    fn extremes(&self) -> Extremes {
        if self.acc_steps == 0 {
            return Extremes::default();
        }
        let [bx, by] = self.block;
        let mut e = Extremes {
            min: f64::INFINITY,
            steps: self.acc_steps,
            ..Extremes::default()
        };
        for ib in 0..self.nblock[0] {
            for jb in 0..self.nblock[1] {
                let wx = ((ib + 1) * bx).min(self.ngrid[0]) - ib * bx;
                let wy = ((jb + 1) * by).min(self.ngrid[1]) - jb * by;
                let vol = (wx * wy) as f64 * self.bin_volume;
                let d = self.acc[ib * self.nblock[1] + jb] / (vol * self.acc_steps as f64);
                let at = [
                    self.lo[0] + ((ib * bx) as f64 + 0.5 * wx as f64) * self.d[0],
                    self.lo[1] + ((jb * by) as f64 + 0.5 * wy as f64) * self.d[1],
                ];
                if d < e.min {
                    (e.min, e.min_at) = (d, at);
                }
                if d > e.max {
                    (e.max, e.max_at) = (d, at);
                }
            }
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamRng;
    use crate::simbox::SimBox;

    /// N particles uniform in a 10 × 10 × 5 box with Maxwellian velocities at k_BT = `kbt` on
    /// top of a shear flow u = `shear` · y.
    fn fluid(n: usize, kbt: f64, shear: f64) -> (Particles, SampleGrid, SimBox) {
        let bx = SimBox::periodic([10.0, 10.0, 5.0]);
        let mut rng = StreamRng::new(7, 1);
        let mut p = Particles::with_capacity(n);
        let s = kbt.sqrt();
        for _ in 0..n {
            let pos = [
                10.0 * rng.uniform(),
                10.0 * rng.uniform(),
                5.0 * rng.uniform(),
            ];
            let vel = [
                s * rng.gaussian() + shear * pos[1],
                s * rng.gaussian(),
                s * rng.gaussian(),
            ];
            p.push(pos, vel);
        }
        let mut grid = SampleGrid::new(&bx, 0.5);
        grid.accumulate(&p);
        (p, grid, bx)
    }

    /// The snapshot temperature of a Maxwellian is k_BT within its statistics: dof = 3(N − B),
    /// σ_T/T = sqrt(2/dof) (a χ² of dof degrees); a strong shear (u = 2y, 20 across the box)
    /// adds only its within-bin part, (γ̇h)²/12 to one component, (γ̇h)²/36 = 0.028 on average
    /// for h = 0.5.
    #[test]
    fn temperature_is_relative_to_the_bin_mean_flow() {
        let n = 6000;
        for (shear, excess) in [(0.0, 0.0), (2.0, 1.0 / 36.0)] {
            let (p, grid, bx) = fluid(n, 1.5, shear);
            let mut m = HealthMonitor::new(&grid, 1.5, 0.005);
            let h = m.measure(&p, &grid, &FluxBalance::empty(), n as u64, bx.volume());
            assert_eq!(h.flags, HEALTH_PRESENT);
            assert_eq!(h.nonfinite, 0);
            let occupied = 400.0; // 20 × 20 bins, 15 particles each on average
            assert!((h.dof - 3.0 * (n as f64 - occupied)).abs() < 1e-9, "{h:?}");
            let se = (2.0 / h.dof).sqrt();
            let want = 1.5 + excess;
            assert!(
                (h.temperature / want - 1.0).abs() < 4.0 * se,
                "shear {shear}: k_BT {} want {want} ± {}",
                h.temperature,
                4.0 * se * want
            );
        }
    }

    /// A block holding twice its share of particles is the maximum, the mean density is
    /// N/V, and a non-finite particle is counted, not binned.
    #[test]
    fn density_extremes_and_nonfinite() {
        let (mut p, _, bx) = fluid(6000, 1.0, 0.0);
        // 60 more particles, the mean content of a 1 × 1 × 5 block, into [0, 1)²
        for k in 0..60 {
            let f = k as f64 / 60.0;
            p.push([f, (7.0 * f) % 1.0, 5.0 * f], [0.0; 3]);
        }
        p.push([1.0, 1.0, 1.0], [f64::NAN, 0.0, 0.0]);
        let mut grid = SampleGrid::new(&bx, 0.5);
        grid.accumulate(&p);
        let mut m = HealthMonitor::new(&grid, 1.0, 0.005);
        let h = m.measure(&p, &grid, &FluxBalance::empty(), 6000, bx.volume());
        assert_eq!(h.nonfinite, 1);
        assert_eq!(h.blocks, 100);
        assert_eq!(h.density_steps, 1);
        assert!((h.density_mean - 6061.0 / 500.0).abs() < 1e-12);
        // the crowded block: 60 + its own 60 ± sqrt(60) (Poisson) over the mean 60: 2 ± 0.13,
        // bounds at 3σ; the other blocks reach 1 + 3 · 0.13 at most
        let crowded = h.density_max / h.density_mean;
        assert!(crowded > 1.6 && crowded < 2.4, "{h:?}");
        assert!(
            h.density_min > 0.0 && h.density_min < h.density_mean,
            "{h:?}"
        );
        assert_eq!(h.density_max_at, [0.5, 0.5], "{h:?}");
    }

    /// The extremes say where: the crowded block [0, 1)² and an emptied block [7, 8) × [2, 3)
    /// are reported at their centres.
    #[test]
    fn density_extremes_are_placed_at_their_blocks() {
        let (full, _, bx) = fluid(6000, 1.0, 0.0);
        let mut p = Particles::with_capacity(6200);
        for i in 0..full.len() {
            let r = full.pos(i);
            if !((7.0..8.0).contains(&r[0]) && (2.0..3.0).contains(&r[1])) {
                p.push(r, [0.0; 3]);
            }
        }
        for k in 0..60 {
            let f = k as f64 / 60.0;
            p.push([f, (7.0 * f) % 1.0, 5.0 * f], [0.0; 3]);
        }
        let mut grid = SampleGrid::new(&bx, 0.5);
        grid.accumulate(&p);
        let mut m = HealthMonitor::new(&grid, 1.0, 0.005);
        let h = m.measure(&p, &grid, &FluxBalance::empty(), 6000, bx.volume());
        assert_eq!(h.density_min, 0.0, "{h:?}");
        assert_eq!(h.density_min_at, [7.5, 2.5], "{h:?}");
        assert_eq!(h.density_max_at, [0.5, 0.5], "{h:?}");
    }
}
