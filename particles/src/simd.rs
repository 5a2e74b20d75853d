//! The per-candidate passes of the neighbour list, in a scalar version and an AVX-512 one
//! (x86-64 with AVX-512 F, DQ and VL, detected at run time), which give bit-identical results:
//! the same IEEE operations in the same order on each candidate, eight candidates at a time.
//!
//! * [`filter_list`]: the force loop's pass over one particle's stored neighbours (r_c + skin)
//!   keeping those with 0 < r² < r_c², r = r_i − r_j by minimum image.
//! * [`gather_partners`]: the kept pairs' v_i − v_j and noise keys.
//! * [`scan_range`]: the list build's pass over a contiguous range of a neighbour cell's
//!   particles keeping those with r² < (r_c + skin)², the cell's periodic shift already applied.
//!
//! The filters write the kept candidates contiguously into buffers of [`BATCH`] slots (the
//! pair data of a [`PairBatch`] for the first); a call looks at no more than [`CHUNK`]
//! candidates, so it keeps at most that many, and the vector version may write (zeros) up to
//! 8 slots past the last one it keeps.

/// Candidates looked at per filter call.
pub const CHUNK: usize = 64;

/// Slots of a filter's output buffers: [`CHUNK`] plus one vector of spill.
pub const BATCH: usize = CHUNK + 8;

use crate::force::PairBatch;

/// Which version of the filters a list uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Portable scalar code.
    Scalar,
    /// AVX-512 (F, DQ, VL) vectors of eight f64.
    Avx512,
}

impl Kernel {
    /// The fastest version this CPU runs, unless the environment variable
    /// `TRIPLE_DECKER_SIMD` asks for the scalar one (`off`, `0` or `scalar`; `on`, `1` or
    /// `avx512` ask for the fastest). Any other value, or `avx512` on a CPU without it, is
    /// reported once on stderr with the accepted values, and the fastest version runs.
    pub fn detect() -> Self {
        let best = Self::best_available();
        let Ok(v) = std::env::var("TRIPLE_DECKER_SIMD") else {
            return best;
        };
        match v.as_str() {
            "off" | "0" | "scalar" => return Kernel::Scalar,
            "on" | "1" | "" => return best,
            "avx512" if best == Kernel::Avx512 => return best,
            _ => {}
        }
        static WARNED: std::sync::Once = std::sync::Once::new();
        WARNED.call_once(|| {
            eprintln!(
                "warning: TRIPLE_DECKER_SIMD={v:?} is not a kernel this CPU runs (accepted: \
                 off, 0, scalar, on, 1{}); using the {} kernel",
                if best == Kernel::Avx512 {
                    ", avx512"
                } else {
                    ""
                },
                best.name()
            );
        });
        best
    }

    /// The fastest version this CPU runs.
    pub fn best_available() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return Kernel::Avx512;
            }
        }
        Kernel::Scalar
    }

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx512 => "avx512",
        }
    }
}

/// Positions and minimum-image lengths for [`filter_list`].
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
    /// Half box lengths (∞ on a non-periodic axis) and box lengths.
    pub h: [f64; 3],
    pub l: [f64; 3],
}

/// Keep the neighbours j in `list` (at most [`CHUNK`], each < the length of the frame's arrays)
/// of the particle at `ri` with 0 < r² < `rc2`; r = r_i − r_j by minimum image. Returns how
/// many were kept, in list order.
///
/// # Safety
/// Every index in `list` must be below the length of `f.x`, `f.y` and `f.z`, and `kernel`
/// must be one this CPU runs ([`Kernel::best_available`] or scalar).
#[inline(always)]
pub unsafe fn filter_list(
    kernel: Kernel,
    list: &[u32],
    ri: [f64; 3],
    f: &Frame,
    rc2: f64,
    out: &mut PairBatch,
) -> usize {
    debug_assert!(list.len() <= CHUNK);
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller's contract
        Kernel::Avx512 => unsafe { avx512::filter_list(list, ri, f, rc2, out) },
        _ => unsafe { filter_list_scalar(list, ri, f, rc2, out) },
    }
}

/// Scalar [`filter_list`].
///
/// # Safety
/// As [`filter_list`].
#[inline(always)]
pub unsafe fn filter_list_scalar(
    list: &[u32],
    ri: [f64; 3],
    f: &Frame,
    rc2: f64,
    out: &mut PairBatch,
) -> usize {
    let (h, l) = (f.h, f.l);
    let mut m = 0;
    for &j in list {
        let ju = j as usize;
        debug_assert!(ju < f.x.len() && ju < f.y.len() && ju < f.z.len());
        // SAFETY: ju below the arrays' length (the caller's contract)
        let (xj, yj, zj) = unsafe {
            (
                *f.x.get_unchecked(ju),
                *f.y.get_unchecked(ju),
                *f.z.get_unchecked(ju),
            )
        };
        let mut dx = ri[0] - xj;
        let mut dy = ri[1] - yj;
        let mut dz = ri[2] - zj;
        dx += l[0] * (f64::from(dx < -h[0]) - f64::from(dx > h[0]));
        dy += l[1] * (f64::from(dy < -h[1]) - f64::from(dy > h[1]));
        dz += l[2] * (f64::from(dz < -h[2]) - f64::from(dz > h[2]));
        let r2 = dx * dx + dy * dy + dz * dz;
        out.j[m] = j;
        out.dx[m] = dx;
        out.dy[m] = dy;
        out.dz[m] = dz;
        out.r2[m] = r2;
        m += usize::from(r2 < rc2 && r2 > 0.0);
    }
    m
}

/// Per-particle arrays a pair's partner is looked up in.
#[derive(Clone, Copy)]
pub struct Partners<'a> {
    pub v: [&'a [f64]; 3],
    pub tag: &'a [u64],
    pub keys: &'a [u64],
}

/// Fill slots `0..b.lanes` of `b` from its partners `b.j`: v_i − v_j, and the noise key of the
/// pair, the lower tag's key and the higher tag (ξ_ij = ξ_ji).
///
/// # Safety
/// `b.j[..b.lanes]` must be below the length of every array of `p`, `b.lanes ≤ BATCH` a
/// multiple of 8 for the vector kernel, and `kernel` one this CPU runs.
#[inline(always)]
pub unsafe fn gather_partners(
    kernel: Kernel,
    b: &mut PairBatch,
    vi: [f64; 3],
    ti: u64,
    ki: u64,
    p: &Partners,
) {
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller's contract
        Kernel::Avx512 => unsafe { avx512::gather_partners(b, vi, ti, ki, p) },
        _ => {
            let [vx, vy, vz] = p.v;
            for q in 0..b.lanes {
                let j = b.j[q] as usize;
                debug_assert!(j < p.tag.len());
                // SAFETY: j below the arrays' length (the caller's contract)
                let (tj, kj) = unsafe {
                    b.dvx[q] = vi[0] - vx.get_unchecked(j);
                    b.dvy[q] = vi[1] - vy.get_unchecked(j);
                    b.dvz[q] = vi[2] - vz.get_unchecked(j);
                    (*p.tag.get_unchecked(j), *p.keys.get_unchecked(j))
                };
                let lower = ti < tj;
                b.key[q] = if lower { ki } else { kj };
                b.other[q] = if lower { tj } else { ti };
            }
        }
    }
}

/// Append to `out` (from slot `m`) the indices j in `lo..hi` (at most [`CHUNK`] of them, below
/// the length of `x`, `y`, `z`) with |s − r_j|² < `cut2`, s the shifted position of particle i.
/// Returns the new count.
///
/// # Safety
/// `hi` must not exceed the length of `x`, `y`, `z`, `hi − lo ≤ CHUNK`, `m + hi − lo ≤ CHUNK`
/// slots must be free (`m ≤` [`CHUNK`] minus the range), and `kernel` must be one this CPU runs.
#[inline(always)]
pub unsafe fn scan_range(
    kernel: Kernel,
    range: std::ops::Range<usize>,
    s: [f64; 3],
    pos: [&[f64]; 3],
    cut2: f64,
    out: &mut [u32; BATCH],
    m: usize,
) -> usize {
    let (lo, hi) = (range.start, range.end);
    let [x, y, z] = pos;
    debug_assert!(hi <= x.len() && hi <= y.len() && hi <= z.len());
    debug_assert!(lo <= hi && m + (hi - lo) <= CHUNK);
    match kernel {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller's contract
        Kernel::Avx512 => unsafe { avx512::scan_range(lo, hi, s, pos, cut2, out, m) },
        _ => {
            let mut m = m;
            for j in lo..hi {
                // SAFETY: j < hi ≤ the arrays' length, m < CHUNK (the caller's contract)
                unsafe {
                    let dx = s[0] - *x.get_unchecked(j);
                    let dy = s[1] - *y.get_unchecked(j);
                    let dz = s[2] - *z.get_unchecked(j);
                    *out.get_unchecked_mut(m) = j as u32;
                    m += usize::from(dx * dx + dy * dy + dz * dz < cut2);
                }
            }
            m
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Frame, Partners, BATCH};
    use crate::force::PairBatch;
    use std::arch::x86_64::*;

    /// Lanes `0..n` of eight (n ≤ 8).
    #[inline(always)]
    fn lanes(n: usize) -> __mmask8 {
        if n >= 8 {
            0xff
        } else {
            ((1u32 << n) - 1) as __mmask8
        }
    }

    /// x + l (1[x < −h] − 1[x > h]), as the scalar filter (0 and ±1 as f64, then one multiply
    /// and one add).
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn min_image(d: __m512d, h: __m512d, nh: __m512d, l: __m512d) -> __m512d {
        let zero = _mm512_setzero_pd();
        let one = _mm512_set1_pd(1.0);
        let lt = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(d, nh), zero, one);
        let gt = _mm512_mask_blend_pd(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(d, h), zero, one);
        _mm512_add_pd(d, _mm512_mul_pd(l, _mm512_sub_pd(lt, gt)))
    }

    /// (dx dx + dy dy) + dz dz, in the scalar order.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn norm2(dx: __m512d, dy: __m512d, dz: __m512d) -> __m512d {
        _mm512_add_pd(
            _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
            _mm512_mul_pd(dz, dz),
        )
    }

    /// # Safety
    /// As [`super::filter_list`], on a CPU with AVX-512 F, DQ and VL.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,popcnt")]
    pub unsafe fn filter_list(
        list: &[u32],
        ri: [f64; 3],
        f: &Frame,
        rc2: f64,
        out: &mut PairBatch,
    ) -> usize {
        let [xi, yi, zi] = ri.map(|v| _mm512_set1_pd(v));
        let h = f.h.map(|v| _mm512_set1_pd(v));
        let nh = f.h.map(|v| _mm512_set1_pd(-v));
        let l = f.l.map(|v| _mm512_set1_pd(v));
        let rc2v = _mm512_set1_pd(rc2);
        let zero = _mm512_setzero_pd();
        let mut m = 0usize;
        let mut k = 0usize;
        while k < list.len() {
            let live = lanes(list.len() - k);
            // SAFETY: the live lanes read list[k..k + 8] within the list, and gather
            // indices below the arrays' length (the caller's contract); m + 8 ≤ BATCH since
            // at most CHUNK candidates are looked at and m ≤ k.
            unsafe {
                let idx = _mm256_maskz_loadu_epi32(live, list.as_ptr().add(k) as *const i32);
                let xj = _mm512_mask_i32gather_pd::<8>(zero, live, idx, f.x.as_ptr());
                let yj = _mm512_mask_i32gather_pd::<8>(zero, live, idx, f.y.as_ptr());
                let zj = _mm512_mask_i32gather_pd::<8>(zero, live, idx, f.z.as_ptr());
                let dx = min_image(_mm512_sub_pd(xi, xj), h[0], nh[0], l[0]);
                let dy = min_image(_mm512_sub_pd(yi, yj), h[1], nh[1], l[1]);
                let dz = min_image(_mm512_sub_pd(zi, zj), h[2], nh[2], l[2]);
                let r2 = norm2(dx, dy, dz);
                let keep = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(live, r2, rc2v)
                    & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(r2, zero);
                debug_assert!(m + 8 <= BATCH);
                _mm256_storeu_epi32(
                    out.j.as_mut_ptr().add(m) as *mut i32,
                    _mm256_maskz_compress_epi32(keep, idx),
                );
                for (o, v) in [(&mut out.dx, dx), (&mut out.dy, dy), (&mut out.dz, dz)] {
                    _mm512_storeu_pd(o.as_mut_ptr().add(m), _mm512_maskz_compress_pd(keep, v));
                }
                _mm512_storeu_pd(
                    out.r2.as_mut_ptr().add(m),
                    _mm512_maskz_compress_pd(keep, r2),
                );
                m += keep.count_ones() as usize;
            }
            k += 8;
        }
        m
    }

    /// # Safety
    /// As [`super::gather_partners`], on a CPU with AVX-512 F, DQ and VL.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    pub unsafe fn gather_partners(b: &mut PairBatch, vi: [f64; 3], ti: u64, ki: u64, p: &Partners) {
        let vi = vi.map(|v| _mm512_set1_pd(v));
        let tiv = _mm512_set1_epi64(ti as i64);
        let kiv = _mm512_set1_epi64(ki as i64);
        let mut c = 0;
        while c < b.lanes {
            debug_assert!(c + 8 <= BATCH);
            // SAFETY: slots c..c + 8 ≤ lanes ≤ BATCH; the indices are below the arrays'
            // length (the caller's contract)
            unsafe {
                let idx = _mm256_loadu_si256(b.j.as_ptr().add(c) as *const __m256i);
                for (a, out) in [&mut b.dvx, &mut b.dvy, &mut b.dvz].into_iter().enumerate() {
                    let vj = _mm512_i32gather_pd::<8>(idx, p.v[a].as_ptr());
                    _mm512_storeu_pd(out.as_mut_ptr().add(c), _mm512_sub_pd(vi[a], vj));
                }
                let tj = _mm512_i32gather_epi64::<8>(idx, p.tag.as_ptr() as *const i64);
                let kj = _mm512_i32gather_epi64::<8>(idx, p.keys.as_ptr() as *const i64);
                let lower = _mm512_cmplt_epu64_mask(tiv, tj);
                _mm512_storeu_si512(
                    b.key.as_mut_ptr().add(c) as *mut __m512i,
                    _mm512_mask_blend_epi64(lower, kj, kiv),
                );
                _mm512_storeu_si512(
                    b.other.as_mut_ptr().add(c) as *mut __m512i,
                    _mm512_mask_blend_epi64(lower, tiv, tj),
                );
            }
            c += 8;
        }
    }

    /// # Safety
    /// As [`super::scan_range`], on a CPU with AVX-512 F, DQ and VL.
    #[inline]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl,popcnt")]
    pub unsafe fn scan_range(
        lo: usize,
        hi: usize,
        s: [f64; 3],
        [x, y, z]: [&[f64]; 3],
        cut2: f64,
        out: &mut [u32; BATCH],
        m: usize,
    ) -> usize {
        let [sx, sy, sz] = s.map(|v| _mm512_set1_pd(v));
        let cut2v = _mm512_set1_pd(cut2);
        let step = _mm256_set1_epi32(8);
        let mut idx = _mm256_add_epi32(
            _mm256_set1_epi32(lo as i32),
            _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
        );
        let mut m = m;
        let mut j = lo;
        while j < hi {
            let live = lanes(hi - j);
            // SAFETY: the live lanes read x[j..hi] etc. within the arrays; m + 8 ≤ BATCH as
            // m + (hi − lo) ≤ CHUNK (the caller's contract).
            unsafe {
                let dx = _mm512_sub_pd(sx, _mm512_maskz_loadu_pd(live, x.as_ptr().add(j)));
                let dy = _mm512_sub_pd(sy, _mm512_maskz_loadu_pd(live, y.as_ptr().add(j)));
                let dz = _mm512_sub_pd(sz, _mm512_maskz_loadu_pd(live, z.as_ptr().add(j)));
                let keep = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(live, norm2(dx, dy, dz), cut2v);
                debug_assert!(m + 8 <= BATCH);
                _mm256_storeu_epi32(
                    out.as_mut_ptr().add(m) as *mut i32,
                    _mm256_maskz_compress_epi32(keep, idx),
                );
                m += keep.count_ones() as usize;
            }
            idx = _mm256_add_epi32(idx, step);
            j += 8;
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::StreamRng;

    fn cloud(n: usize, len: f64, seed: u64) -> [Vec<f64>; 3] {
        let mut r = StreamRng::new(seed, 7);
        let mut c = [Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..n {
            for a in c.iter_mut() {
                a.push(len * r.uniform());
            }
        }
        c
    }

    /// The vector filters keep exactly the scalar ones' candidates with bit-identical r and r²,
    /// over lists of every length 0..=CHUNK, periodic and not, with coincident particles.
    #[test]
    fn vector_filters_match_scalar_bit_for_bit() {
        if Kernel::best_available() != Kernel::Avx512 {
            eprintln!("skipped: this CPU has no AVX-512 (the scalar filter is the only one)");
            return;
        }
        let len = 3.0;
        let [x, y, mut z] = cloud(200, len, 3);
        z[5] = z[4]; // a coincident pair (r² = 0) must be dropped by both
        let (xs, ys) = (x.clone(), y.clone());
        let mut x = x;
        x[5] = xs[4];
        let mut y = y;
        y[5] = ys[4];
        let mut r = StreamRng::new(9, 1);
        for periodic in [true, false] {
            let h = if periodic {
                [0.5 * len; 3]
            } else {
                [f64::INFINITY; 3]
            };
            let f = Frame {
                x: &x,
                y: &y,
                z: &z,
                h,
                l: [len; 3],
            };
            for n in 0..=CHUNK {
                let list: Vec<u32> = (0..n).map(|_| r.below(200) as u32).collect();
                let i = if n % 3 == 0 { 4 } else { r.below(200) };
                let ri = [x[i], y[i], z[i]];
                let (mut a, mut b) = (PairBatch::default(), PairBatch::default());
                let ma = unsafe { filter_list_scalar(&list, ri, &f, 1.0, &mut a) };
                let mb = unsafe { filter_list(Kernel::Avx512, &list, ri, &f, 1.0, &mut b) };
                assert_eq!(ma, mb, "kept count, list of {n}");
                for q in 0..ma {
                    assert_eq!(a.j[q], b.j[q]);
                    assert_eq!(a.dx[q].to_bits(), b.dx[q].to_bits());
                    assert_eq!(a.dy[q].to_bits(), b.dy[q].to_bits());
                    assert_eq!(a.dz[q].to_bits(), b.dz[q].to_bits());
                    assert_eq!(a.r2[q].to_bits(), b.r2[q].to_bits());
                }
                let lo = r.below(200 - n);
                let s = [ri[0] + 0.1, ri[1], ri[2] - 0.2];
                let pos = [&x[..], &y[..], &z[..]];
                let mut oa = [0u32; BATCH];
                let mut ob = [0u32; BATCH];
                let ka = unsafe { scan_range(Kernel::Scalar, lo..lo + n, s, pos, 1.7, &mut oa, 0) };
                let kb = unsafe { scan_range(Kernel::Avx512, lo..lo + n, s, pos, 1.7, &mut ob, 0) };
                assert_eq!(oa[..ka], ob[..kb], "scan of {n}");
            }
        }
    }
}
