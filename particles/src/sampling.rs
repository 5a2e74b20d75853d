//! Velocity and density sampling: particle data is accumulated every step on a fine x–y grid
//! over the window since the last reset; `sample` aggregates the grid bins inside a cell centred
//! at each requested point.

use crate::simbox::SimBox;
use crate::storage::Particles;
use serde::{Deserialize, Serialize};

/// Window statistics at one sampling point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub x: f64,
    pub y: f64,
    /// Mean velocity components.
    pub u: f64,
    pub v: f64,
    /// Variance of the particle velocities (per particle sample).
    pub var_u: f64,
    pub var_v: f64,
    /// Number of particle samples (particles x steps) in the cell.
    pub count: u64,
    /// Mean number density in the cell.
    pub density: f64,
}

/// Accumulation grid over the x–y extent of a box (full depth in z).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SampleGrid {
    pub lo: [f64; 2],
    pub n: [usize; 2],
    pub d: [f64; 2],
    pub depth: f64,
    /// Per bin: sum u, sum v, sum u^2, sum v^2, count.
    sums: Vec<[f64; 5]>,
    pub steps: u64,
}

impl SampleGrid {
    /// Grid with bins of edge about `res` (adjusted to divide the box).
    pub fn new(bx: &SimBox, res: f64) -> Self {
        let nx = ((bx.len[0] / res).round() as usize).max(1);
        let ny = ((bx.len[1] / res).round() as usize).max(1);
        Self {
            lo: [bx.lo[0], bx.lo[1]],
            n: [nx, ny],
            d: [bx.len[0] / nx as f64, bx.len[1] / ny as f64],
            depth: bx.len[2],
            sums: vec![[0.0; 5]; nx * ny],
            steps: 0,
        }
    }

    pub fn reset(&mut self) {
        self.sums.iter_mut().for_each(|s| *s = [0.0; 5]);
        self.steps = 0;
    }

    #[inline]
    fn bin(&self, k: usize, c: f64) -> usize {
        crate::simbox::bin_index((c - self.lo[k]) / self.d[k], self.n[k])
    }

    /// Grid bins (n_x · n_y).
    pub fn bins(&self) -> usize {
        self.sums.len()
    }

    /// Index of the bin holding (x, y) (clamped to the grid).
    #[inline]
    pub fn bin_of(&self, x: f64, y: f64) -> usize {
        self.bin(0, x) * self.n[1] + self.bin(1, y)
    }

    /// Particle samples accumulated in bin (ix, iy) over the window.
    #[inline]
    pub fn bin_count(&self, ix: usize, iy: usize) -> f64 {
        self.sums[ix * self.n[1] + iy][4]
    }

    /// Add the current state as one sample.
    pub fn accumulate(&mut self, p: &Particles) {
        for i in 0..p.len() {
            let bx = self.bin(0, p.x[i]);
            let by = self.bin(1, p.y[i]);
            let s = &mut self.sums[bx * self.n[1] + by];
            let (u, v) = (p.vx[i], p.vy[i]);
            s[0] += u;
            s[1] += v;
            s[2] += u * u;
            s[3] += v * v;
            s[4] += 1.0;
        }
        self.steps += 1;
    }

    /// Statistics over cells of size `cell` (x, y) centred at each point, clipped to the box.
    /// Each grid bin contributes in proportion to the part of it the cell covers, so a cell
    /// centred anywhere (not only on bin edges) averages exactly the cell's own volume for a
    /// field that is linear within a bin: no half-bin shift of the sampled position.
    pub fn sample(&self, points: &[[f64; 2]], cell: [f64; 2]) -> Vec<Sample> {
        points
            .iter()
            .map(|&pt| {
                let mut acc = [0.0; 5];
                let mut wsum = 0.0;
                let mut span = [(0.0f64, 0.0f64); 2];
                let mut range = [(0usize, 0usize); 2];
                for k in 0..2 {
                    let a = ((pt[k] - 0.5 * cell[k] - self.lo[k]) / self.d[k])
                        .clamp(0.0, self.n[k] as f64);
                    let b = ((pt[k] + 0.5 * cell[k] - self.lo[k]) / self.d[k])
                        .clamp(0.0, self.n[k] as f64);
                    span[k] = (a, b);
                    range[k] = (a.floor() as usize, (b.ceil() as usize).min(self.n[k]));
                }
                let overlap = |k: usize, i: usize| -> f64 {
                    let (a, b) = span[k];
                    ((i as f64 + 1.0).min(b) - (i as f64).max(a)).max(0.0)
                };
                for ix in range[0].0..range[0].1 {
                    let wx = overlap(0, ix);
                    if wx <= 0.0 {
                        continue;
                    }
                    for iy in range[1].0..range[1].1 {
                        let w = wx * overlap(1, iy);
                        if w <= 0.0 {
                            continue;
                        }
                        let s = &self.sums[ix * self.n[1] + iy];
                        for q in 0..5 {
                            acc[q] += w * s[q];
                        }
                        wsum += w;
                    }
                }
                let c = acc[4];
                let (u, v, vu, vv) = if c > 0.0 {
                    let u = acc[0] / c;
                    let v = acc[1] / c;
                    (
                        u,
                        v,
                        (acc[2] / c - u * u).max(0.0),
                        (acc[3] / c - v * v).max(0.0),
                    )
                } else {
                    (0.0, 0.0, 0.0, 0.0)
                };
                let vol = wsum * self.d[0] * self.d[1] * self.depth;
                let density = if vol > 0.0 && self.steps > 0 {
                    c / (vol * self.steps as f64)
                } else {
                    0.0
                };
                Sample {
                    x: pt[0],
                    y: pt[1],
                    u,
                    v,
                    var_u: vu,
                    var_v: vv,
                    count: c.round() as u64,
                    density,
                }
            })
            .collect()
    }
}
