//! The pair pass of one x-slab (see [`crate::verlet`]): for each of the slab's particles i, its
//! stored neighbours are filtered to those inside r_c ([`crate::simd::filter_list`]) and the
//! partners' velocities and noise keys gathered ([`crate::simd::gather_partners`]) into a batch
//! that collects the pairs of consecutive particles; when it is full the forces of all its
//! pairs are evaluated back to back ([`PairForce::pair_batch`]: independent iterations, which
//! the compiler turns into vector code) and then added particle by particle in list order:
//! F_ij to i, −F_ij into the slab's buffer slot of j (Newton's third law), then i's sum into
//! its slot, the same additions in the same order as one particle at a time.
//!
//! The pass is compiled once per filter version ([`crate::simd::Kernel`]: scalar, AVX2, NEON,
//! AVX-512), with that instruction set enabled so that the batched forces become vector code of
//! its width; every version performs the same IEEE operations in the same order on every pair
//! (Rust does not fuse multiply–adds), so forces and trajectories are bit-identical whichever
//! runs.

use crate::force::{BatchOut, PairBatch, PairForce, BATCH};
use crate::simd::{with_filters, Filters, Frame, Kernel, Partners, CHUNK};
use crate::slab::Slab;

/// Particles whose pairs one batch collects at most.
const SEGMENTS: usize = 64;

/// Everything a slab's pair pass reads, cut to the particle count n.
pub(crate) struct PassInputs<'a, F> {
    pub pf: &'a F,
    pub frame: Frame<'a>,
    /// Velocities, tags and per-particle noise keys of this evaluation
    /// ([`crate::rng::tag_key`]).
    pub partners: Partners<'a>,
    pub rc2: f64,
    pub sqrt_dt: f64,
}

/// The pair pass of slab `sl` with filter version `kernel` (the scalar one if this CPU does not
/// run it).
///
/// # Safety
/// The list of `sl` must hold indices below n, the length of every array of `c`, and its
/// buffers `own + next` slots (as [`crate::verlet::VerletList`] builds them for n particles).
pub(crate) unsafe fn slab_pairs<F: PairForce>(kernel: Kernel, c: &PassInputs<F>, sl: &mut Slab) {
    // SAFETY: the caller's contract
    with_filters!(kernel, |k| unsafe { slab_pairs_body(k, c, sl) })
}

#[inline(always)]
unsafe fn slab_pairs_body<F: PairForce, K: Filters>(kernel: K, c: &PassInputs<F>, sl: &mut Slab) {
    let (lo, hi) = (sl.lo, sl.hi);
    let own = hi - lo;
    // slot of partner j outside the own range: j - next_lo + own (for a slab followed by the
    // next one in memory this is j - lo, as inside it)
    let next_off = own.wrapping_sub(sl.next_lo);
    let [ox, oy, oz] = &mut sl.buf;
    ox.fill(0.0);
    oy.fill(0.0);
    oz.fill(0.0);
    let slots = ox.len();
    debug_assert!(oy.len() == slots && oz.len() == slots && own <= slots);
    let (pf, f, partners) = (c.pf, &c.frame, &c.partners);
    let (tag, keys) = (partners.tag, partners.keys);
    let [vx, vy, vz] = partners.v;
    let mut batch = PairBatch::default();
    let mut out = BatchOut::default();
    // the particles whose pairs are in the batch: (slot k, end of its pairs, whether they are
    // its last); and the running sum of the particle being summed
    let mut segs = [(0u32, 0u32, false); SEGMENTS];
    let mut ns = 0;
    let mut m = 0;
    let mut sums = Sums {
        buf: [ox, oy, oz],
        lo,
        hi,
        next_off,
        acc: [0.0; 3],
        virial: 0.0,
    };
    for i in lo..hi {
        let k = i - lo;
        let ri = [f.x[i], f.y[i], f.z[i]];
        let vi = [vx[i], vy[i], vz[i]];
        let (ti, ki) = (tag[i], keys[i]);
        let list = &sl.js[sl.off[k] as usize..sl.off[k + 1] as usize];
        for chunk in list.chunks(CHUNK) {
            if m + CHUNK + 8 > BATCH {
                // full in the middle of i's pairs
                segs[ns] = (k as u32, m as u32, false);
                sums.flush::<F, K>(pf, c.sqrt_dt, m, &segs[..=ns], &mut batch, &mut out);
                (ns, m) = (0, 0);
            }
            // SAFETY: list indices < n (the caller's contract); m + CHUNK + 8 ≤ BATCH
            let m1 = unsafe { kernel.filter_list(chunk, ri, f, c.rc2, &mut batch, m) };
            // partners' velocities and noise keys
            // SAFETY: every slot of the batch holds a list index < n (those the filters
            // wrote, or the zeros of its start); m1 + 8 ≤ BATCH
            unsafe { kernel.gather_partners(&mut batch, m..m1, vi, ti, ki, partners) };
            m = m1;
        }
        segs[ns] = (k as u32, m as u32, true);
        ns += 1;
        if ns == SEGMENTS || m + CHUNK + 8 > BATCH {
            sums.flush::<F, K>(pf, c.sqrt_dt, m, &segs[..ns], &mut batch, &mut out);
            (ns, m) = (0, 0);
        }
    }
    sums.flush::<F, K>(pf, c.sqrt_dt, m, &segs[..ns], &mut batch, &mut out);
    sl.virial = sums.virial;
}

/// The force sums of a slab's pair pass.
struct Sums<'a> {
    /// The slab's force buffers.
    buf: [&'a mut Vec<f64>; 3],
    lo: usize,
    hi: usize,
    /// Slot of partner j outside the own range: j + next_off.
    next_off: usize,
    /// Sum of the forces on the particle being summed.
    acc: [f64; 3],
    virial: f64,
}

impl Sums<'_> {
    /// Evaluate the forces of the first `m` pairs of `batch` and add them in pair order: the
    /// pairs of `segs` (slot k, end of its pairs, whether they are its last) in turn, F_ij to
    /// i's running sum and −F_ij to j's slot, i's sum to its slot after its last pairs.
    #[inline(always)]
    fn flush<F: PairForce, K: Filters>(
        &mut self,
        pf: &F,
        sqrt_dt: f64,
        m: usize,
        segs: &[(u32, u32, bool)],
        batch: &mut PairBatch,
        out: &mut BatchOut,
    ) {
        batch.len = m;
        batch.lanes = if K::VECTOR { m.next_multiple_of(8) } else { m };
        pf.pair_batch(batch, sqrt_dt, out);
        let (lo, hi, next_off) = (self.lo, self.hi, self.next_off);
        let [ox, oy, oz] = &mut self.buf;
        let slots = ox.len();
        debug_assert!(oy.len() == slots && oz.len() == slots);
        let mut acc = self.acc;
        let mut vir = self.virial;
        let mut q = 0;
        for &(k, end, last) in segs {
            for q in q..end as usize {
                let j = batch.j[q] as usize;
                let t = if j >= lo && j < hi {
                    j - lo
                } else {
                    j.wrapping_add(next_off)
                };
                debug_assert!(t < slots);
                let fr = out.f_over_r[q];
                let fx = fr * batch.dx[q];
                let fy = fr * batch.dy[q];
                let fz = fr * batch.dz[q];
                acc[0] += fx;
                acc[1] += fy;
                acc[2] += fz;
                // SAFETY: t < slots, the length of ox, oy, oz (the slab's list holds indices
                // of its own and the next slab's particles)
                unsafe {
                    *ox.get_unchecked_mut(t) -= fx;
                    *oy.get_unchecked_mut(t) -= fy;
                    *oz.get_unchecked_mut(t) -= fz;
                }
                vir += out.virial[q];
            }
            q = end as usize;
            if last {
                let k = k as usize;
                ox[k] += acc[0];
                oy[k] += acc[1];
                oz[k] += acc[2];
                acc = [0.0; 3];
            }
        }
        self.acc = acc;
        self.virial = vir;
    }
}
