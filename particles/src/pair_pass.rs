//! The pair pass of one x-slab (see [`crate::verlet`]): for each of the slab's particles i, its
//! stored neighbours are filtered to those inside r_c ([`crate::simd::filter_list`]), the
//! partners' velocities and noise keys gathered ([`crate::simd::gather_partners`]), the pair
//! forces of the batch evaluated back to back ([`PairForce::pair_batch`]: independent
//! iterations, which the compiler turns into vector code where the CPU has it), and then added
//! in list order: F_ij to i, −F_ij into the slab's buffer slot of j (Newton's third law).
//!
//! The pass is compiled twice, portable and for AVX-512; both versions perform the same IEEE
//! operations in the same order on every pair (Rust does not fuse multiply–adds), so forces and
//! trajectories are bit-identical whichever runs.

use crate::force::{BatchOut, PairBatch, PairForce};
use crate::simd::{filter_list, gather_partners, Frame, Kernel, Partners, CHUNK};
use crate::verlet::Slab;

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

/// The pair pass of slab `sl` with filter version `kernel` (one this CPU runs).
///
/// # Safety
/// The list of `sl` must hold indices below n, the length of every array of `c`, and its
/// buffers `own + next` slots (as [`crate::verlet::VerletList`] builds them for n particles).
pub(crate) unsafe fn slab_pairs<F: PairForce>(kernel: Kernel, c: &PassInputs<F>, sl: &mut Slab) {
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller's contract; the kernel is one the CPU runs
        Kernel::Avx512 => unsafe { slab_pairs_avx512(c, sl) },
        // SAFETY: the caller's contract
        _ => unsafe { slab_pairs_body(Kernel::Scalar, c, sl) },
    }
}

/// [`slab_pairs_body`] compiled for AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma,bmi2,popcnt")]
unsafe fn slab_pairs_avx512<F: PairForce>(c: &PassInputs<F>, sl: &mut Slab) {
    // SAFETY: the caller's contract
    unsafe { slab_pairs_body(Kernel::Avx512, c, sl) }
}

#[inline(always)]
unsafe fn slab_pairs_body<F: PairForce>(kernel: Kernel, c: &PassInputs<F>, sl: &mut Slab) {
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
    let mut vir = 0.0;
    let mut batch = PairBatch::default();
    let mut out = BatchOut::default();
    for i in lo..hi {
        let k = i - lo;
        let ri = [f.x[i], f.y[i], f.z[i]];
        let (vxi, vyi, vzi) = (vx[i], vy[i], vz[i]);
        let (ti, ki) = (tag[i], keys[i]);
        let mut acc = [0.0; 3];
        let list = &sl.js[sl.off[k] as usize..sl.off[k + 1] as usize];
        for chunk in list.chunks(CHUNK) {
            // SAFETY: list indices < n (the caller's contract); the kernel runs on this CPU
            let m = unsafe { filter_list(kernel, chunk, ri, f, c.rc2, &mut batch) };
            batch.len = m;
            batch.lanes = if kernel == Kernel::Scalar {
                m
            } else {
                m.next_multiple_of(8)
            };
            // partners' velocities and noise keys
            // SAFETY: every slot below BATCH holds a list index < n (those the filter wrote,
            // or the zeros of the batch's start); the kernel runs on this CPU
            unsafe { gather_partners(kernel, &mut batch, [vxi, vyi, vzi], ti, ki, partners) };
            pf.pair_batch(&batch, c.sqrt_dt, &mut out);
            // sums in list order (the order that makes the forces independent of threads)
            for q in 0..m {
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
                // SAFETY: t < slots, the length of ox, oy, oz (the caller's contract)
                unsafe {
                    *ox.get_unchecked_mut(t) -= fx;
                    *oy.get_unchecked_mut(t) -= fy;
                    *oz.get_unchecked_mut(t) -= fz;
                }
                vir += out.virial[q];
            }
        }
        ox[k] += acc[0];
        oy[k] += acc[1];
        oz[k] += acc[2];
    }
    sl.virial = vir;
}
