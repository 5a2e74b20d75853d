//! The per-candidate passes of the neighbour list in four versions with bit-identical results
//! (the same IEEE operations in the same order on each candidate): scalar; AVX2 (x86-64, four
//! candidates at a time) and NEON (aarch64, two), both written once over the vectors of the
//! `pulp` crate ([`lanes`]); and AVX-512 (F, DQ, VL; eight at a time, with compress stores).
//! The CPU's features are detected at run time ([`Kernel::detect`]).
//!
//! * [`filter_list`]: the force loop's pass over one particle's stored neighbours (r_c + skin)
//!   keeping those with 0 < r² < r_c², r = r_i − r_j by minimum image.
//! * [`gather_partners`]: the kept pairs' v_i − v_j and noise keys.
//! * [`scan_range`]: the list build's pass over a contiguous range of a neighbour cell's
//!   particles keeping those with r² < (r_c + skin)², the cell's periodic shift already applied.
//!
//! The filters write the kept candidates contiguously into buffers of [`BATCH`] slots (the
//! pair data of a [`PairBatch`] for the first); a call looks at no more than [`CHUNK`]
//! candidates, so it keeps at most that many, and a vector version may write up to 8 slots
//! past the last one it keeps (indices of the list there, or zeros).

/// Candidates looked at per filter call.
pub const CHUNK: usize = 64;

/// Slots of a filter's output buffers: [`CHUNK`] plus one vector of spill.
pub const BATCH: usize = CHUNK + 8;

// a pair batch of the force kernels holds a whole filter call and its spill, in whole vectors
const _: () = assert!(
    crate::force::BATCH.is_multiple_of(8) && crate::force::BATCH >= BATCH,
    "force::BATCH must be a multiple of 8 and at least simd::BATCH"
);

use crate::force::PairBatch;

pub(crate) mod lanes;

/// Which version of the filters a list uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// Portable scalar code.
    Scalar,
    /// AVX2 (x86-64-v3: AVX2, FMA, BMI1/2) vectors of four f64, through `pulp`.
    Avx2,
    /// AVX-512 (F, DQ, VL) vectors of eight f64.
    Avx512,
    /// NEON (aarch64) vectors of two f64, through `pulp`.
    Neon,
}

/// Accepted values of `TRIPLE_DECKER_SIMD`.
const ACCEPTED: &str = "off, 0, scalar, on, 1, avx2, avx512, neon";

impl Kernel {
    /// Every version, slowest first.
    pub const ALL: [Kernel; 4] = [Kernel::Scalar, Kernel::Neon, Kernel::Avx2, Kernel::Avx512];

    /// The fastest version this CPU runs, unless the environment variable
    /// `TRIPLE_DECKER_SIMD` asks for another: `off`, `0` or `scalar` for the scalar one; `avx2`,
    /// `avx512` or `neon` for that one; `on`, `1` or empty for the fastest. Any other value,
    /// or a version this CPU does not run, is reported once on stderr with the accepted values
    /// and the versions this CPU runs, and the fastest version runs.
    pub fn detect() -> Self {
        let best = Self::best_available();
        let Ok(v) = std::env::var("TRIPLE_DECKER_SIMD") else {
            return best;
        };
        let asked = match v.as_str() {
            "off" | "0" | "scalar" => Some(Kernel::Scalar),
            "on" | "1" | "" => Some(best),
            "avx2" => Some(Kernel::Avx2),
            "avx512" => Some(Kernel::Avx512),
            "neon" => Some(Kernel::Neon),
            _ => None,
        };
        if let Some(k) = asked.filter(|k| k.is_available()) {
            return k;
        }
        static WARNED: std::sync::Once = std::sync::Once::new();
        WARNED.call_once(|| {
            let runs: Vec<&str> = Self::available().iter().map(|k| k.name()).collect();
            eprintln!(
                "warning: TRIPLE_DECKER_SIMD={v:?} is not a kernel this CPU runs (accepted: \
                 {ACCEPTED}; this CPU runs {}); using the {} kernel",
                runs.join(", "),
                best.name()
            );
        });
        best
    }

    /// Whether this CPU runs this version.
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => pulp::x86::V3::is_available(),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => {
                std::is_x86_feature_detected!("avx512f")
                    && std::is_x86_feature_detected!("avx512dq")
                    && std::is_x86_feature_detected!("avx512vl")
            }
            #[cfg(target_arch = "aarch64")]
            Kernel::Neon => pulp::aarch64::Neon::is_available(),
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// The versions this CPU runs, slowest (scalar) first.
    pub fn available() -> Vec<Kernel> {
        Self::ALL.into_iter().filter(|k| k.is_available()).collect()
    }

    /// The fastest version this CPU runs.
    pub fn best_available() -> Self {
        Self::available().pop().unwrap_or(Kernel::Scalar)
    }

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
            Kernel::Neon => "neon",
        }
    }
}

/// One version of the three filters, for code generic over it (see [`with_filters!`]).
pub(crate) trait Filters: Copy {
    /// Whether the version rounds a batch up to whole vectors of 8 slots.
    const VECTOR: bool;

    /// [`filter_list`] in this version.
    ///
    /// # Safety
    /// As [`filter_list`].
    unsafe fn filter_list(
        self,
        list: &[u32],
        ri: [f64; 3],
        f: &Frame,
        rc2: f64,
        out: &mut PairBatch,
        m: usize,
    ) -> usize;

    /// [`gather_partners`] in this version.
    ///
    /// # Safety
    /// As [`gather_partners`].
    unsafe fn gather_partners(
        self,
        b: &mut PairBatch,
        slots: std::ops::Range<usize>,
        vi: [f64; 3],
        ti: u64,
        ki: u64,
        p: &Partners,
    );

    /// [`scan_range`] in this version.
    ///
    /// # Safety
    /// As [`scan_range`].
    #[allow(clippy::too_many_arguments)]
    unsafe fn scan_range(
        self,
        range: std::ops::Range<usize>,
        s: [f64; 3],
        pos: [&[f64]; 3],
        cut2: f64,
        out: &mut [u32; BATCH],
        m: usize,
    ) -> usize;
}

/// The scalar filters.
#[derive(Clone, Copy)]
pub(crate) struct ScalarFilters;

/// The filters of [`lanes`] on the vectors of `S` (AVX2 or NEON).
#[derive(Clone, Copy)]
pub(crate) struct Vector<S>(pub S);

/// The AVX-512 filters; only to be used inside [`avx512_context`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx512Filters;

impl Filters for ScalarFilters {
    const VECTOR: bool = false;

    #[inline(always)]
    unsafe fn filter_list(
        self,
        list: &[u32],
        ri: [f64; 3],
        f: &Frame,
        rc2: f64,
        out: &mut PairBatch,
        m: usize,
    ) -> usize {
        // SAFETY: the caller's contract
        unsafe { filter_list_scalar(list, ri, f, rc2, out, m) }
    }

    #[inline(always)]
    unsafe fn gather_partners(
        self,
        b: &mut PairBatch,
        slots: std::ops::Range<usize>,
        vi: [f64; 3],
        ti: u64,
        ki: u64,
        p: &Partners,
    ) {
        // SAFETY: the caller's contract
        unsafe { gather_partners_scalar(b, slots, vi, ti, ki, p) }
    }

    #[inline(always)]
    unsafe fn scan_range(
        self,
        range: std::ops::Range<usize>,
        s: [f64; 3],
        pos: [&[f64]; 3],
        cut2: f64,
        out: &mut [u32; BATCH],
        m: usize,
    ) -> usize {
        // SAFETY: the caller's contract
        unsafe { scan_range_scalar(range, s, pos, cut2, out, m) }
    }
}

impl<S: lanes::Lanes> Filters for Vector<S> {
    const VECTOR: bool = true;

    #[inline(always)]
    unsafe fn filter_list(
        self,
        list: &[u32],
        ri: [f64; 3],
        f: &Frame,
        rc2: f64,
        out: &mut PairBatch,
        m: usize,
    ) -> usize {
        // SAFETY: the caller's contract
        unsafe { lanes::filter_list(self.0, list, ri, f, rc2, out, m) }
    }

    #[inline(always)]
    unsafe fn gather_partners(
        self,
        b: &mut PairBatch,
        slots: std::ops::Range<usize>,
        vi: [f64; 3],
        ti: u64,
        ki: u64,
        p: &Partners,
    ) {
        // SAFETY: the caller's contract
        unsafe { lanes::gather_partners(self.0, b, slots, vi, ti, ki, p) }
    }

    #[inline(always)]
    unsafe fn scan_range(
        self,
        range: std::ops::Range<usize>,
        s: [f64; 3],
        pos: [&[f64]; 3],
        cut2: f64,
        out: &mut [u32; BATCH],
        m: usize,
    ) -> usize {
        // SAFETY: the caller's contract
        unsafe { lanes::scan_range(self.0, range.start, range.end, s, pos, cut2, out, m) }
    }
}

#[cfg(target_arch = "x86_64")]
impl Filters for Avx512Filters {
    const VECTOR: bool = true;

    #[inline(always)]
    unsafe fn filter_list(
        self,
        list: &[u32],
        ri: [f64; 3],
        f: &Frame,
        rc2: f64,
        out: &mut PairBatch,
        m: usize,
    ) -> usize {
        // SAFETY: the caller's contract; inside avx512_context the CPU has AVX-512
        unsafe { avx512::filter_list(list, ri, f, rc2, out, m) }
    }

    #[inline(always)]
    unsafe fn gather_partners(
        self,
        b: &mut PairBatch,
        slots: std::ops::Range<usize>,
        vi: [f64; 3],
        ti: u64,
        ki: u64,
        p: &Partners,
    ) {
        // SAFETY: as above
        unsafe { avx512::gather_partners(b, slots, vi, ti, ki, p) }
    }

    #[inline(always)]
    unsafe fn scan_range(
        self,
        range: std::ops::Range<usize>,
        s: [f64; 3],
        pos: [&[f64]; 3],
        cut2: f64,
        out: &mut [u32; BATCH],
        m: usize,
    ) -> usize {
        // SAFETY: as above
        unsafe { avx512::scan_range(range.start, range.end, s, pos, cut2, out, m) }
    }
}

/// `f(Avx512Filters)` compiled for AVX-512 (and AVX2, FMA, BMI2), so that what `f` inlines is
/// vector code.
///
/// # Safety
/// The CPU must have AVX-512 F, DQ and VL ([`Kernel::is_available`]).
#[cfg(target_arch = "x86_64")]
#[inline]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma,bmi1,bmi2,popcnt")]
pub(crate) unsafe fn avx512_context<R>(f: impl FnOnce(Avx512Filters) -> R) -> R {
    f(Avx512Filters)
}

/// Evaluate `$body` with `$k` bound to the [`Filters`] of `$kernel`, compiled for that
/// version's instruction set (a version this CPU does not run falls back to the scalar one).
macro_rules! with_filters {
    ($kernel:expr, |$k:ident| $body:expr) => {
        match $kernel {
            #[cfg(target_arch = "x86_64")]
            $crate::simd::Kernel::Avx512 if $crate::simd::Kernel::Avx512.is_available() => {
                let f = move |$k: $crate::simd::Avx512Filters| $body;
                // SAFETY: the CPU has AVX-512 (checked in the guard)
                unsafe { $crate::simd::avx512_context(f) }
            }
            #[cfg(target_arch = "x86_64")]
            $crate::simd::Kernel::Avx2 if pulp::x86::V3::is_available() => {
                match pulp::x86::V3::try_new() {
                    Some(s) => pulp::Simd::vectorize(s, move || {
                        let $k = $crate::simd::Vector(s);
                        $body
                    }),
                    None => {
                        let $k = $crate::simd::ScalarFilters;
                        $body
                    }
                }
            }
            #[cfg(target_arch = "aarch64")]
            $crate::simd::Kernel::Neon if pulp::aarch64::Neon::is_available() => {
                match pulp::aarch64::Neon::try_new() {
                    Some(s) => pulp::Simd::vectorize(s, move || {
                        let $k = $crate::simd::Vector(s);
                        $body
                    }),
                    None => {
                        let $k = $crate::simd::ScalarFilters;
                        $body
                    }
                }
            }
            _ => {
                let $k = $crate::simd::ScalarFilters;
                $body
            }
        }
    };
}
pub(crate) use with_filters;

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

/// Append to the pairs of `out` (from slot `m`) the neighbours j in `list` (at most [`CHUNK`],
/// each < the length of the frame's arrays) of the particle at `ri` with 0 < r² < `rc2`;
/// r = r_i − r_j by minimum image. Returns the new count; the kept pairs are in list order.
///
/// # Safety
/// Every index in `list` must be below the length of `f.x`, `f.y` and `f.z`, and
/// `m + list.len() + 8 ≤` [`crate::force::BATCH`].
pub unsafe fn filter_list(
    kernel: Kernel,
    list: &[u32],
    ri: [f64; 3],
    f: &Frame,
    rc2: f64,
    out: &mut PairBatch,
    m: usize,
) -> usize {
    debug_assert!(list.len() <= CHUNK && m + list.len() + 8 <= crate::force::BATCH);
    // SAFETY: the caller's contract
    with_filters!(kernel, |k| unsafe {
        k.filter_list(list, ri, f, rc2, out, m)
    })
}

/// Scalar [`filter_list`].
///
/// # Safety
/// As [`filter_list`].
#[inline(always)]
unsafe fn filter_list_scalar(
    list: &[u32],
    ri: [f64; 3],
    f: &Frame,
    rc2: f64,
    out: &mut PairBatch,
    m: usize,
) -> usize {
    let (h, l) = (f.h, f.l);
    let mut m = m;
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

/// Fill `slots` of `b` (the pairs of particle i) from their partners `b.j`: v_i − v_j, and the
/// noise key of the pair, the lower tag's key and the higher tag (ξ_ij = ξ_ji). A vector
/// kernel fills whole vectors from `slots.start`, so up to 7 slots past the end too.
///
/// # Safety
/// Every `b.j[q]` for q in `slots.start..slots.end + 8` (capped at [`crate::force::BATCH`])
/// must be below the length of every array of `p`, and `slots.end + 8 ≤`
/// [`crate::force::BATCH`].
pub unsafe fn gather_partners(
    kernel: Kernel,
    b: &mut PairBatch,
    slots: std::ops::Range<usize>,
    vi: [f64; 3],
    ti: u64,
    ki: u64,
    p: &Partners,
) {
    debug_assert!(slots.start <= slots.end && slots.end + 8 <= crate::force::BATCH);
    // SAFETY: the caller's contract
    with_filters!(kernel, |k| unsafe {
        k.gather_partners(b, slots, vi, ti, ki, p)
    })
}

/// Scalar [`gather_partners`].
///
/// # Safety
/// As [`gather_partners`].
#[inline(always)]
unsafe fn gather_partners_scalar(
    b: &mut PairBatch,
    slots: std::ops::Range<usize>,
    vi: [f64; 3],
    ti: u64,
    ki: u64,
    p: &Partners,
) {
    let [vx, vy, vz] = p.v;
    for q in slots {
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

/// Append to `out` (from slot `m`) the indices j in `lo..hi` (at most [`CHUNK`] of them, below
/// the length of `x`, `y`, `z`) with |s − r_j|² < `cut2`, s the shifted position of particle i.
/// Returns the new count.
///
/// # Safety
/// `hi` must not exceed the length of `x`, `y`, `z`, `hi − lo ≤ CHUNK`, and `m + hi − lo ≤ CHUNK`
/// slots must be free (`m ≤` [`CHUNK`] minus the range).
pub unsafe fn scan_range(
    kernel: Kernel,
    range: std::ops::Range<usize>,
    s: [f64; 3],
    pos: [&[f64]; 3],
    cut2: f64,
    out: &mut [u32; BATCH],
    m: usize,
) -> usize {
    // SAFETY: the caller's contract
    with_filters!(kernel, |k| unsafe {
        k.scan_range(range, s, pos, cut2, out, m)
    })
}

/// Scalar [`scan_range`].
///
/// # Safety
/// As [`scan_range`].
#[inline(always)]
unsafe fn scan_range_scalar(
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

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Frame, Partners, BATCH};
    use crate::force::{PairBatch, BATCH as PAIRS};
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
        m: usize,
    ) -> usize {
        let [xi, yi, zi] = ri.map(|v| _mm512_set1_pd(v));
        let h = f.h.map(|v| _mm512_set1_pd(v));
        let nh = f.h.map(|v| _mm512_set1_pd(-v));
        let l = f.l.map(|v| _mm512_set1_pd(v));
        let rc2v = _mm512_set1_pd(rc2);
        let zero = _mm512_setzero_pd();
        let mut m = m;
        let mut k = 0usize;
        while k < list.len() {
            let live = lanes(list.len() - k);
            // SAFETY: the live lanes read list[k..k + 8] within the list, and gather
            // indices below the arrays' length (the caller's contract); m + 8 ≤ PAIRS since
            // m grows by at most the k ≤ list.len() candidates looked at (the caller's
            // contract).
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
                debug_assert!(m + 8 <= PAIRS);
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
    pub unsafe fn gather_partners(
        b: &mut PairBatch,
        slots: std::ops::Range<usize>,
        vi: [f64; 3],
        ti: u64,
        ki: u64,
        p: &Partners,
    ) {
        let vi = vi.map(|v| _mm512_set1_pd(v));
        let tiv = _mm512_set1_epi64(ti as i64);
        let kiv = _mm512_set1_epi64(ki as i64);
        let mut c = slots.start;
        while c < slots.end {
            debug_assert!(c + 8 <= PAIRS);
            // SAFETY: slots c..c + 8 < slots.end + 8 ≤ PAIRS; the indices there are below
            // the arrays' length (the caller's contract)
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

    /// Every vector kernel this CPU runs keeps exactly the scalar filters' candidates with
    /// bit-identical r and r², and gathers the same partner data, over lists of every length
    /// 0..=CHUNK, periodic and not, with coincident particles.
    #[test]
    fn vector_filters_match_scalar_bit_for_bit() {
        let kernels: Vec<Kernel> = Kernel::available()
            .into_iter()
            .filter(|&k| k != Kernel::Scalar)
            .collect();
        if kernels.is_empty() {
            eprintln!("skipped: this CPU runs only the scalar filters");
            return;
        }
        eprintln!("vector kernels tested: {kernels:?}");
        let len = 3.0;
        let [x, y, mut z] = cloud(200, len, 3);
        z[5] = z[4]; // a coincident pair (r² = 0) must be dropped by both
        let (xs, ys) = (x.clone(), y.clone());
        let mut x = x;
        x[5] = xs[4];
        let mut y = y;
        y[5] = ys[4];
        let [vx, vy, vz] = cloud(200, 2.0, 5);
        let mut r = StreamRng::new(9, 1);
        let tag: Vec<u64> = (0..200).map(|_| r.below(1000) as u64).collect();
        let keys: Vec<u64> = (0..200).map(|_| r.next_u64()).collect();
        let partners = Partners {
            v: [&vx, &vy, &vz],
            tag: &tag,
            keys: &keys,
        };
        for kernel in kernels {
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
                    // appended from slot 0 and after the pairs of another particle
                    for m0 in [0, 37] {
                        let (mut a, mut b) = (PairBatch::default(), PairBatch::default());
                        let ea =
                            unsafe { filter_list(Kernel::Scalar, &list, ri, &f, 1.0, &mut a, m0) };
                        let eb = unsafe { filter_list(kernel, &list, ri, &f, 1.0, &mut b, m0) };
                        assert_eq!(ea, eb, "{kernel:?}: kept count, list of {n} from {m0}");
                        for q in m0..ea {
                            assert_eq!(a.j[q], b.j[q]);
                            assert_eq!(a.dx[q].to_bits(), b.dx[q].to_bits());
                            assert_eq!(a.dy[q].to_bits(), b.dy[q].to_bits());
                            assert_eq!(a.dz[q].to_bits(), b.dz[q].to_bits());
                            assert_eq!(a.r2[q].to_bits(), b.r2[q].to_bits());
                        }
                        // the partners of the kept pairs
                        let (vi, ti, ki) = ([vx[i], vy[i], vz[i]], tag[i], keys[i]);
                        unsafe {
                            gather_partners(Kernel::Scalar, &mut a, m0..ea, vi, ti, ki, &partners)
                        };
                        unsafe { gather_partners(kernel, &mut b, m0..eb, vi, ti, ki, &partners) };
                        for q in m0..ea {
                            assert_eq!(a.dvx[q].to_bits(), b.dvx[q].to_bits(), "{kernel:?}");
                            assert_eq!(a.dvy[q].to_bits(), b.dvy[q].to_bits(), "{kernel:?}");
                            assert_eq!(a.dvz[q].to_bits(), b.dvz[q].to_bits(), "{kernel:?}");
                            assert_eq!(
                                (a.key[q], a.other[q]),
                                (b.key[q], b.other[q]),
                                "{kernel:?}"
                            );
                        }
                    }
                    let lo = r.below(200 - n);
                    let s = [ri[0] + 0.1, ri[1], ri[2] - 0.2];
                    let pos = [&x[..], &y[..], &z[..]];
                    for m0 in [0, CHUNK - n] {
                        let mut oa = [0u32; BATCH];
                        let mut ob = [0u32; BATCH];
                        let ka = unsafe {
                            scan_range(Kernel::Scalar, lo..lo + n, s, pos, 1.7, &mut oa, m0)
                        };
                        let kb =
                            unsafe { scan_range(kernel, lo..lo + n, s, pos, 1.7, &mut ob, m0) };
                        assert_eq!(oa[..ka], ob[..kb], "{kernel:?}: scan of {n} from {m0}");
                    }
                }
            }
        }
    }

    /// The environment variable's names map to the kernels, and every kernel reports whether
    /// this CPU runs it (scalar always).
    #[test]
    fn kernel_names_and_availability() {
        assert!(Kernel::Scalar.is_available());
        assert_eq!(Kernel::available()[0], Kernel::Scalar);
        assert!(Kernel::best_available().is_available());
        for k in Kernel::ALL {
            assert!(ACCEPTED.contains(k.name()) || k == Kernel::Scalar);
        }
    }
}
