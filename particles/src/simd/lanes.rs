//! The filters of [`super`] written once over the vectors of the `pulp` crate ([`pulp::Simd`]:
//! four f64 lanes on AVX2, two on NEON), with the same IEEE operations in the same order on each
//! lane as the scalar versions. What `pulp` has no portable form of (gathers by u32 index, a
//! lane mask as bits, compress stores) is the [`Lanes`] trait: portable defaults, and permutes
//! from a table on AVX2.

use super::{Frame, Partners, BATCH};
use crate::force::{PairBatch, BATCH as PAIRS};
use pulp::Simd;

/// Lanes of the widest vector the kernels use (AVX-512: 8 f64).
const MAX_LANES: usize = 8;

/// The operations of the filters beyond [`pulp::Simd`].
pub(crate) trait Lanes: Simd {
    /// `x[idx[l]]` in lane l.
    ///
    /// # Safety
    /// `idx` points to [`Simd::F64_LANES`] indices, each below the length of the array at `x`.
    #[inline(always)]
    unsafe fn gather_f64(self, x: *const f64, idx: *const u32) -> Self::f64s {
        let mut v = [0.0f64; MAX_LANES];
        for (l, o) in v.iter_mut().enumerate().take(Self::F64_LANES) {
            // SAFETY: the caller's contract
            *o = unsafe { *x.add(*idx.add(l) as usize) };
        }
        // SAFETY: f64s is F64_LANES f64 (plain old data), within v
        unsafe { (v.as_ptr() as *const Self::f64s).read_unaligned() }
    }

    /// `x[idx[l]]` in lane l.
    ///
    /// # Safety
    /// As [`Lanes::gather_f64`].
    #[inline(always)]
    unsafe fn gather_u64(self, x: *const u64, idx: *const u32) -> Self::u64s {
        let mut v = [0u64; MAX_LANES];
        for (l, o) in v.iter_mut().enumerate().take(Self::U64_LANES) {
            // SAFETY: the caller's contract
            *o = unsafe { *x.add(*idx.add(l) as usize) };
        }
        // SAFETY: u64s is U64_LANES u64 (plain old data), within v
        unsafe { (v.as_ptr() as *const Self::u64s).read_unaligned() }
    }

    /// Bit l set where lane l of `m` is true.
    #[inline(always)]
    fn bits(self, m: Self::m64s) -> u32 {
        let ones = self.select_u64s(m, self.splat_u64s(1), self.splat_u64s(0));
        let mut v = [0u64; MAX_LANES];
        self.partial_store_u64s(&mut v[..Self::U64_LANES], ones);
        v.iter()
            .take(Self::U64_LANES)
            .enumerate()
            .fold(0, |b, (l, &x)| b | ((x as u32) << l))
    }

    /// Write the lanes of `v` whose bit is set in `bits` to `dst[0..]` in lane order; may write
    /// up to [`Simd::F64_LANES`] slots.
    ///
    /// # Safety
    /// `dst` must be valid for [`Simd::F64_LANES`] writes.
    #[inline(always)]
    unsafe fn compress_f64(self, bits: u32, v: Self::f64s, dst: *mut f64) {
        let mut a = [0.0f64; MAX_LANES];
        self.partial_store_f64s(&mut a[..Self::F64_LANES], v);
        let mut c = 0;
        for (l, &x) in a.iter().enumerate().take(Self::F64_LANES) {
            // SAFETY: c ≤ l < F64_LANES (the caller's contract)
            unsafe { *dst.add(c) = x };
            c += ((bits >> l) & 1) as usize;
        }
    }

    /// Write `src[l]` for the lanes l whose bit is set in `bits` to `dst[0..]` in lane order,
    /// and other values of `src[..F64_LANES]` after them, up to [`Simd::F64_LANES`] slots.
    ///
    /// # Safety
    /// `src` must be valid for [`Simd::F64_LANES`] reads and `dst` for as many writes.
    #[inline(always)]
    unsafe fn compress_u32(self, bits: u32, src: *const u32, dst: *mut u32) {
        let mut c = 0;
        for l in 0..Self::F64_LANES {
            // SAFETY: c ≤ l < F64_LANES (the caller's contract)
            unsafe { *dst.add(c) = *src.add(l) };
            c += ((bits >> l) & 1) as usize;
        }
    }
}

/// The minimum image d + l (1[d < −h] − 1[d > h]), as the scalar filter.
#[inline(always)]
fn min_image<S: Simd>(s: S, d: S::f64s, h: S::f64s, nh: S::f64s, l: S::f64s) -> S::f64s {
    let one = s.splat_f64s(1.0);
    let zero = s.splat_f64s(0.0);
    let lt = s.select_f64s(s.less_than_f64s(d, nh), one, zero);
    let gt = s.select_f64s(s.greater_than_f64s(d, h), one, zero);
    s.add_f64s(d, s.mul_f64s(l, s.sub_f64s(lt, gt)))
}

/// (dx dx + dy dy) + dz dz, in the scalar order.
#[inline(always)]
fn norm2<S: Simd>(s: S, dx: S::f64s, dy: S::f64s, dz: S::f64s) -> S::f64s {
    s.add_f64s(
        s.add_f64s(s.mul_f64s(dx, dx), s.mul_f64s(dy, dy)),
        s.mul_f64s(dz, dz),
    )
}

/// Bits of the first `n` lanes.
#[inline(always)]
fn live_bits(n: usize) -> u32 {
    if n >= 32 {
        u32::MAX
    } else {
        (1u32 << n) - 1
    }
}

/// # Safety
/// As [`super::filter_list`].
#[inline(always)]
pub(crate) unsafe fn filter_list<S: Lanes>(
    s: S,
    list: &[u32],
    ri: [f64; 3],
    f: &Frame,
    rc2: f64,
    out: &mut PairBatch,
    m: usize,
) -> usize {
    let w = S::F64_LANES;
    let [xi, yi, zi] = ri.map(|v| s.splat_f64s(v));
    let h = f.h.map(|v| s.splat_f64s(v));
    let nh = f.h.map(|v| s.splat_f64s(-v));
    let l = f.l.map(|v| s.splat_f64s(v));
    let rc2v = s.splat_f64s(rc2);
    let zero = s.splat_f64s(0.0);
    let n = list.len();
    // the last, partial vector's indices, padded with a valid one
    let mut pad = [0u32; MAX_LANES];
    let mut m = m;
    let mut k = 0usize;
    while k < n {
        let live = n - k;
        let idx = if live >= w {
            // SAFETY: k + w ≤ n
            unsafe { list.as_ptr().add(k) }
        } else {
            pad.fill(list[k]);
            pad[..live].copy_from_slice(&list[k..]);
            pad.as_ptr()
        };
        debug_assert!(m + w <= PAIRS);
        // SAFETY: w indices at idx, each below the arrays' length (the caller's contract);
        // m + w ≤ PAIRS since m grows by at most the k candidates looked at (the caller's
        // contract: m₀ + list.len() + 8 ≤ PAIRS)
        unsafe {
            let xj = s.gather_f64(f.x.as_ptr(), idx);
            let yj = s.gather_f64(f.y.as_ptr(), idx);
            let zj = s.gather_f64(f.z.as_ptr(), idx);
            let dx = min_image(s, s.sub_f64s(xi, xj), h[0], nh[0], l[0]);
            let dy = min_image(s, s.sub_f64s(yi, yj), h[1], nh[1], l[1]);
            let dz = min_image(s, s.sub_f64s(zi, zj), h[2], nh[2], l[2]);
            let r2 = norm2(s, dx, dy, dz);
            let keep = s.and_m64s(s.less_than_f64s(r2, rc2v), s.greater_than_f64s(r2, zero));
            let bits = s.bits(keep) & live_bits(live);
            s.compress_u32(bits, idx, out.j.as_mut_ptr().add(m));
            s.compress_f64(bits, dx, out.dx.as_mut_ptr().add(m));
            s.compress_f64(bits, dy, out.dy.as_mut_ptr().add(m));
            s.compress_f64(bits, dz, out.dz.as_mut_ptr().add(m));
            s.compress_f64(bits, r2, out.r2.as_mut_ptr().add(m));
            m += bits.count_ones() as usize;
        }
        k += w;
    }
    m
}

/// # Safety
/// As [`super::gather_partners`].
#[inline(always)]
pub(crate) unsafe fn gather_partners<S: Lanes>(
    s: S,
    b: &mut PairBatch,
    slots: std::ops::Range<usize>,
    vi: [f64; 3],
    ti: u64,
    ki: u64,
    p: &Partners,
) {
    let w = S::F64_LANES;
    let vi = vi.map(|v| s.splat_f64s(v));
    let tiv = s.splat_u64s(ti);
    let kiv = s.splat_u64s(ki);
    let mut c = slots.start;
    while c < slots.end {
        debug_assert!(c + w <= PAIRS);
        // SAFETY: slots c..c + w < slots.end + 8 ≤ PAIRS; the indices there are below the
        // arrays' length (the caller's contract)
        unsafe {
            let idx = b.j.as_ptr().add(c);
            for (a, out) in [&mut b.dvx, &mut b.dvy, &mut b.dvz].into_iter().enumerate() {
                let vj = s.gather_f64(p.v[a].as_ptr(), idx);
                (out.as_mut_ptr().add(c) as *mut S::f64s).write_unaligned(s.sub_f64s(vi[a], vj));
            }
            let tj = s.gather_u64(p.tag.as_ptr(), idx);
            let kj = s.gather_u64(p.keys.as_ptr(), idx);
            let lower = s.less_than_u64s(tiv, tj);
            (b.key.as_mut_ptr().add(c) as *mut S::u64s)
                .write_unaligned(s.select_u64s(lower, kiv, kj));
            (b.other.as_mut_ptr().add(c) as *mut S::u64s)
                .write_unaligned(s.select_u64s(lower, tj, tiv));
        }
        c += w;
    }
}

/// # Safety
/// As [`super::scan_range`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn scan_range<S: Lanes>(
    s: S,
    lo: usize,
    hi: usize,
    sh: [f64; 3],
    [x, y, z]: [&[f64]; 3],
    cut2: f64,
    out: &mut [u32; BATCH],
    m: usize,
) -> usize {
    let w = S::F64_LANES;
    let [sx, sy, sz] = sh.map(|v| s.splat_f64s(v));
    let cut2v = s.splat_f64s(cut2);
    let mut m = m;
    let mut j = lo;
    while j < hi {
        let live = hi - j;
        let (xj, yj, zj) = if live >= w {
            // SAFETY: j + w ≤ hi ≤ the arrays' length (the caller's contract)
            unsafe {
                (
                    (x.as_ptr().add(j) as *const S::f64s).read_unaligned(),
                    (y.as_ptr().add(j) as *const S::f64s).read_unaligned(),
                    (z.as_ptr().add(j) as *const S::f64s).read_unaligned(),
                )
            }
        } else {
            (
                s.partial_load_f64s(&x[j..hi]),
                s.partial_load_f64s(&y[j..hi]),
                s.partial_load_f64s(&z[j..hi]),
            )
        };
        let dx = s.sub_f64s(sx, xj);
        let dy = s.sub_f64s(sy, yj);
        let dz = s.sub_f64s(sz, zj);
        let keep = s.less_than_f64s(norm2(s, dx, dy, dz), cut2v);
        let bits = s.bits(keep) & live_bits(live);
        let mut iota = [0u32; MAX_LANES];
        for (q, v) in iota.iter_mut().enumerate() {
            *v = (j + q) as u32;
        }
        debug_assert!(m + w <= BATCH);
        // SAFETY: m + w ≤ BATCH as m + (hi − lo) ≤ CHUNK (the caller's contract)
        unsafe { s.compress_u32(bits, iota.as_ptr(), out.as_mut_ptr().add(m)) };
        m += bits.count_ones() as usize;
        j += w;
    }
    m
}

#[cfg(target_arch = "aarch64")]
impl Lanes for pulp::aarch64::Neon {}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Lanes;
    use pulp::x86::V3;
    use std::arch::x86_64::*;

    /// For each 4-bit mask, the 32-bit lanes that move the mask's f64 lanes to the front in
    /// order (and the others after them).
    static PERM_F64: [[u32; 8]; 16] = perm_table(true);
    /// The same for four 32-bit lanes.
    static PERM_U32: [[u32; 8]; 16] = perm_table(false);

    const fn perm_table(pairs: bool) -> [[u32; 8]; 16] {
        let mut t = [[0u32; 8]; 16];
        let mut b = 0;
        while b < 16 {
            let mut order = [0u32; 4];
            let mut c = 0;
            let mut pass = 0;
            while pass < 2 {
                let mut l = 0;
                while l < 4 {
                    let set = (b >> l) & 1 == 1;
                    if set == (pass == 0) {
                        order[c] = l as u32;
                        c += 1;
                    }
                    l += 1;
                }
                pass += 1;
            }
            let mut q = 0;
            while q < 4 {
                if pairs {
                    t[b][2 * q] = 2 * order[q];
                    t[b][2 * q + 1] = 2 * order[q] + 1;
                } else {
                    t[b][q] = order[q];
                    t[b][q + 4] = order[q] + 4;
                }
                q += 1;
            }
            b += 1;
        }
        t
    }

    impl Lanes for V3 {
        #[inline(always)]
        unsafe fn gather_f64(self, x: *const f64, idx: *const u32) -> Self::f64s {
            // SAFETY: the caller's contract
            unsafe {
                pulp::cast(self.avx._mm256_setr_pd(
                    *x.add(*idx as usize),
                    *x.add(*idx.add(1) as usize),
                    *x.add(*idx.add(2) as usize),
                    *x.add(*idx.add(3) as usize),
                ))
            }
        }

        #[inline(always)]
        fn bits(self, m: Self::m64s) -> u32 {
            self.avx._mm256_movemask_pd(pulp::cast(m)) as u32
        }

        #[inline(always)]
        unsafe fn compress_f64(self, bits: u32, v: Self::f64s, dst: *mut f64) {
            let p: __m256i = pulp::cast(PERM_F64[(bits & 15) as usize]);
            let r = self.avx2._mm256_permutevar8x32_ps(pulp::cast(v), p);
            // SAFETY: dst valid for 4 writes (the caller's contract)
            unsafe { self.avx._mm256_storeu_pd(dst, pulp::cast(r)) };
        }

        #[inline(always)]
        unsafe fn compress_u32(self, bits: u32, src: *const u32, dst: *mut u32) {
            let p: __m256i = pulp::cast(PERM_U32[(bits & 15) as usize]);
            // SAFETY: src valid for 4 reads, dst for 4 writes (the caller's contract)
            unsafe {
                let v = self.sse2._mm_loadu_si128(src as *const __m128i);
                let r = self
                    .avx2
                    ._mm256_permutevar8x32_epi32(self.avx._mm256_castsi128_si256(v), p);
                self.sse2
                    ._mm_storeu_si128(dst as *mut __m128i, self.avx._mm256_castsi256_si128(r));
            }
        }
    }

    #[cfg(test)]
    mod tests {
        /// Every mask's table entry moves its set lanes to the front in order.
        #[test]
        fn permutation_tables_put_the_kept_lanes_first() {
            for b in 0..16usize {
                let kept: Vec<u32> = (0..4).filter(|l| b >> l & 1 == 1).collect();
                let pf = super::PERM_F64[b];
                let pu = super::PERM_U32[b];
                for (q, &l) in kept.iter().enumerate() {
                    assert_eq!(pu[q], l, "mask {b:04b}");
                    assert_eq!(
                        [pf[2 * q], pf[2 * q + 1]],
                        [2 * l, 2 * l + 1],
                        "mask {b:04b}"
                    );
                }
                let mut all: Vec<u32> = pu[..4].to_vec();
                all.sort_unstable();
                assert_eq!(all, [0, 1, 2, 3], "mask {b:04b} is a permutation");
            }
        }
    }
}
