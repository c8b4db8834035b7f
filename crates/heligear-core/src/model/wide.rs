//! `L` doubles operated on together: the number type the force law is
//! written in, so that one formula serves one case (`L = 1`) and the lanes
//! of a batch.
//!
//! Every operation is exactly one IEEE operation per lane (no fused
//! multiply-add, no reassociation), so each lane of a result has the bits
//! the scalar operation gives. How the lanes are operated on is the
//! instruction set `I` ([`Isa`]): [`Portable`] writes each operation as a
//! loop over the lanes and leaves the vectors to the compiler (the one-case
//! path, SSE2, other architectures); the crate's own `Avx2` and `Avx512`
//! operate on 256- and 512-bit vectors explicitly, in the kernel's copies
//! compiled for those instruction sets, so that the vector width does not
//! depend on how the compiler regroups unrolled scalars
//! (`bench/README.md`). Those two stay private to the crate: operating on
//! them is only sound in code compiled for their instruction set and run
//! on a CPU that has it, which the kernel checks at run time.

// Lane loops index several arrays with the same lane `l`: the form the
// vectoriser reads best.
#![allow(clippy::needless_range_loop)]

use std::marker::PhantomData;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// How the lanes of a [`Wide`] are operated on. Every implementation gives
/// each lane the bits of the scalar IEEE operation.
pub trait Isa: Copy + Default + std::fmt::Debug + PartialEq + 'static {
    /// `a + b`, per lane.
    #[inline(always)]
    fn add<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| a[l] + b[l])
    }
    /// `a - b`, per lane.
    #[inline(always)]
    fn sub<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| a[l] - b[l])
    }
    /// `a * b`, per lane.
    #[inline(always)]
    fn mul<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| a[l] * b[l])
    }
    /// `-a` (the sign bit flipped), per lane.
    #[inline(always)]
    fn neg<const L: usize>(a: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| -a[l])
    }
    /// `a > b` (false with a NaN), per lane, as all-ones or zero bits.
    #[inline(always)]
    fn gt<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| lane_mask(a[l] > b[l]))
    }
    /// `a < b` (false with a NaN), per lane, as all-ones or zero bits.
    #[inline(always)]
    fn lt<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| lane_mask(a[l] < b[l]))
    }
    /// `a != b` (true with a NaN), per lane, as all-ones or zero bits.
    #[inline(always)]
    fn ne<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| lane_mask(a[l] != b[l]))
    }
    /// `a` where the mask's lane is set, else `b`.
    #[inline(always)]
    fn select<const L: usize>(m: &[f64; L], a: &[f64; L], b: &[f64; L]) -> [f64; L] {
        std::array::from_fn(|l| if m[l].to_bits() != 0 { a[l] } else { b[l] })
    }
}

/// A comparison's lane: all ones when true, zero when false (the form of
/// a vector comparison's result).
#[inline(always)]
fn lane_mask(b: bool) -> f64 {
    f64::from_bits(if b { u64::MAX } else { 0 })
}

/// Each operation a loop over the lanes, vectorised (or not) by the
/// compiler for the instruction set of the function it is inlined into.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Portable;

impl Isa for Portable {}

/// 256-bit vectors of four lanes, for the kernel's AVX2 copies: a width of
/// a multiple of four lanes runs on `ymm` registers, any other width as
/// [`Portable`]. Only code compiled with AVX2 enabled (and run on a CPU
/// that has it) may operate on it, so it is private to the crate.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Avx2;

/// 512-bit vectors of eight lanes, for the kernel's AVX-512 copies: a
/// width of a multiple of eight lanes runs on `zmm` registers, any other
/// as [`Avx2`]. Only code compiled with AVX-512F enabled (and run on a CPU
/// that has it) may operate on it, so it is private to the crate.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Avx512;

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The vector forms. Each intrinsic is one IEEE operation per lane:
    //! `vaddpd`, `vsubpd`, `vmulpd`, `vcmppd` (ordered and quiet for `>`
    //! and `<`, unordered for `!=`, as Rust's scalar comparisons) and
    //! `vblendvpd` / a masked blend.

    use super::{Avx2, Avx512, Isa, Portable};
    use std::arch::x86_64::*;

    /// Applies `f` to each 256-bit chunk of `a` and `b`.
    ///
    /// Safety: the CPU must have AVX; `L` is a multiple of 4.
    #[inline(always)]
    unsafe fn chunks4<const L: usize>(
        a: &[f64; L],
        b: &[f64; L],
        f: impl Fn(__m256d, __m256d) -> __m256d,
    ) -> [f64; L] {
        let mut out = [0.0; L];
        for k in 0..L / 4 {
            // SAFETY: 4 k + 3 < L; unaligned loads and stores.
            unsafe {
                let r = f(
                    _mm256_loadu_pd(a.as_ptr().add(4 * k)),
                    _mm256_loadu_pd(b.as_ptr().add(4 * k)),
                );
                _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), r);
            }
        }
        out
    }

    /// Applies `f` to each 512-bit chunk of `a` and `b`.
    ///
    /// Safety: the CPU must have AVX-512F; `L` is a multiple of 8.
    #[inline(always)]
    unsafe fn chunks8<const L: usize>(
        a: &[f64; L],
        b: &[f64; L],
        f: impl Fn(__m512d, __m512d) -> __m512d,
    ) -> [f64; L] {
        let mut out = [0.0; L];
        for k in 0..L / 8 {
            // SAFETY: 8 k + 7 < L; unaligned loads and stores.
            unsafe {
                let r = f(
                    _mm512_loadu_pd(a.as_ptr().add(8 * k)),
                    _mm512_loadu_pd(b.as_ptr().add(8 * k)),
                );
                _mm512_storeu_pd(out.as_mut_ptr().add(8 * k), r);
            }
        }
        out
    }

    // SAFETY (every `unsafe` block below): `Avx2` values are only operated
    // on in functions compiled with AVX2 enabled, which run on CPUs that
    // have it (the kernel checks at run time); `Avx512` likewise with
    // AVX-512F. The chunked forms run only for widths that are multiples
    // of the chunk.
    macro_rules! avx2 {
        ($name:ident, $f:expr, $fallback:ident) => {
            #[inline(always)]
            fn $name<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
                if L.is_multiple_of(4) {
                    unsafe { chunks4(a, b, |x, y| $f(x, y)) }
                } else {
                    <Portable as Isa>::$fallback(a, b)
                }
            }
        };
    }

    impl Isa for Avx2 {
        avx2!(add, |x, y| _mm256_add_pd(x, y), add);
        avx2!(sub, |x, y| _mm256_sub_pd(x, y), sub);
        avx2!(mul, |x, y| _mm256_mul_pd(x, y), mul);
        #[inline(always)]
        fn neg<const L: usize>(a: &[f64; L]) -> [f64; L] {
            if L.is_multiple_of(4) {
                // The sign bit flipped, as the scalar negation does.
                unsafe { chunks4(a, a, |x, _| _mm256_xor_pd(x, _mm256_set1_pd(-0.0))) }
            } else {
                <Portable as Isa>::neg(a)
            }
        }
        avx2!(gt, |x, y| _mm256_cmp_pd::<_CMP_GT_OQ>(x, y), gt);
        avx2!(lt, |x, y| _mm256_cmp_pd::<_CMP_LT_OQ>(x, y), lt);
        avx2!(ne, |x, y| _mm256_cmp_pd::<_CMP_NEQ_UQ>(x, y), ne);
        #[inline(always)]
        fn select<const L: usize>(m: &[f64; L], a: &[f64; L], b: &[f64; L]) -> [f64; L] {
            if L.is_multiple_of(4) {
                let mut out = [0.0; L];
                for k in 0..L / 4 {
                    unsafe {
                        let r = _mm256_blendv_pd(
                            _mm256_loadu_pd(b.as_ptr().add(4 * k)),
                            _mm256_loadu_pd(a.as_ptr().add(4 * k)),
                            _mm256_loadu_pd(m.as_ptr().add(4 * k)),
                        );
                        _mm256_storeu_pd(out.as_mut_ptr().add(4 * k), r);
                    }
                }
                out
            } else {
                <Portable as Isa>::select(m, a, b)
            }
        }
    }

    /// A 512-bit comparison as a vector of all-ones or zero lanes.
    ///
    /// Safety: the CPU must have AVX-512F.
    #[inline(always)]
    unsafe fn widen(m: __mmask8) -> __m512d {
        unsafe { _mm512_castsi512_pd(_mm512_maskz_mov_epi64(m, _mm512_set1_epi64(-1))) }
    }

    macro_rules! avx512 {
        ($name:ident, $f:expr) => {
            #[inline(always)]
            fn $name<const L: usize>(a: &[f64; L], b: &[f64; L]) -> [f64; L] {
                if L.is_multiple_of(8) {
                    unsafe { chunks8(a, b, |x, y| $f(x, y)) }
                } else {
                    <Avx2 as Isa>::$name(a, b)
                }
            }
        };
    }

    impl Isa for Avx512 {
        avx512!(add, |x, y| _mm512_add_pd(x, y));
        avx512!(sub, |x, y| _mm512_sub_pd(x, y));
        avx512!(mul, |x, y| _mm512_mul_pd(x, y));
        #[inline(always)]
        fn neg<const L: usize>(a: &[f64; L]) -> [f64; L] {
            if L.is_multiple_of(8) {
                // The sign bit flipped, as the scalar negation does.
                unsafe {
                    chunks8(a, a, |x, _| {
                        _mm512_castsi512_pd(_mm512_xor_si512(
                            _mm512_castpd_si512(x),
                            _mm512_set1_epi64(i64::MIN),
                        ))
                    })
                }
            } else {
                <Avx2 as Isa>::neg(a)
            }
        }
        avx512!(gt, |x, y| widen(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(x, y)));
        avx512!(lt, |x, y| widen(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(x, y)));
        avx512!(ne, |x, y| widen(_mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(x, y)));
        #[inline(always)]
        fn select<const L: usize>(m: &[f64; L], a: &[f64; L], b: &[f64; L]) -> [f64; L] {
            if L.is_multiple_of(8) {
                let mut out = [0.0; L];
                for k in 0..L / 8 {
                    unsafe {
                        let bits = _mm512_castpd_si512(_mm512_loadu_pd(m.as_ptr().add(8 * k)));
                        let mask = _mm512_test_epi64_mask(bits, bits);
                        let r = _mm512_mask_blend_pd(
                            mask,
                            _mm512_loadu_pd(b.as_ptr().add(8 * k)),
                            _mm512_loadu_pd(a.as_ptr().add(8 * k)),
                        );
                        _mm512_storeu_pd(out.as_mut_ptr().add(8 * k), r);
                    }
                }
                out
            } else {
                <Avx2 as Isa>::select(m, a, b)
            }
        }
    }
}

/// `L` doubles, one per lane, operated on by the instruction set `I`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Wide<const L: usize, I: Isa = Portable>(pub [f64; L], PhantomData<I>);

/// The lanes of a comparison: all ones where it holds, zero where not.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Mask<const L: usize, I: Isa = Portable>([f64; L], PhantomData<I>);

impl<const L: usize, I: Isa> Mask<L, I> {
    /// Whether lane `l` holds.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> bool {
        self.0[l].to_bits() != 0
    }
}

impl<const L: usize, I: Isa> Wide<L, I> {
    /// The lanes `v`.
    #[inline(always)]
    pub fn new(v: [f64; L]) -> Self {
        Wide(v, PhantomData)
    }

    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Wide::new([v; L])
    }

    /// `self > o`, per lane.
    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask<L, I> {
        Mask(<I as Isa>::gt(&self.0, &o.0), PhantomData)
    }

    /// `self < o`, per lane.
    #[inline(always)]
    pub fn lt(self, o: Self) -> Mask<L, I> {
        Mask(<I as Isa>::lt(&self.0, &o.0), PhantomData)
    }

    /// `self != o`, per lane.
    #[inline(always)]
    pub fn ne(self, o: Self) -> Mask<L, I> {
        Mask(<I as Isa>::ne(&self.0, &o.0), PhantomData)
    }

    /// `a` where `m`, else `b`, per lane.
    #[inline(always)]
    pub fn select(m: Mask<L, I>, a: Self, b: Self) -> Self {
        Wide::new(<I as Isa>::select(&m.0, &a.0, &b.0))
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident) => {
        impl<const L: usize, I: Isa> $trait for Wide<L, I> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                Wide::new(<I as Isa>::$method(&self.0, &o.0))
            }
        }
        impl<const L: usize, I: Isa> $assign for Wide<L, I> {
            #[inline(always)]
            fn $assign_method(&mut self, o: Self) {
                self.0 = <I as Isa>::$method(&self.0, &o.0);
            }
        }
    };
}

binary!(Add, add, AddAssign, add_assign);
binary!(Sub, sub, SubAssign, sub_assign);

impl<const L: usize, I: Isa> Mul for Wide<L, I> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Wide::new(<I as Isa>::mul(&self.0, &o.0))
    }
}

impl<const L: usize, I: Isa> Neg for Wide<L, I> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Wide::new(<I as Isa>::neg(&self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn each_lane_is_the_scalar_operation_in<I: Isa>() {
        let a = Wide::<8, I>::new([1.5, -0.0, f64::NAN, 3.0, 0.1, -2.5, f64::INFINITY, 7.0]);
        let b = Wide::<8, I>::new([0.25, 0.0, 1.0, -3.0, 0.2, -2.5, 1.0, f64::NAN]);
        for l in 0..8 {
            let (x, y) = (a.0[l], b.0[l]);
            assert_eq!((a + b).0[l].to_bits(), (x + y).to_bits(), "lane {l}");
            assert_eq!((a - b).0[l].to_bits(), (x - y).to_bits(), "lane {l}");
            assert_eq!((a * b).0[l].to_bits(), (x * y).to_bits(), "lane {l}");
            assert_eq!((-a).0[l].to_bits(), (-x).to_bits(), "lane {l}");
            assert_eq!(a.gt(b).lane(l), x > y, "lane {l}");
            assert_eq!(a.lt(b).lane(l), x < y, "lane {l}");
            assert_eq!(a.ne(b).lane(l), x != y, "lane {l}");
            let s = Wide::select(a.lt(b), a, b);
            assert_eq!(s.0[l].to_bits(), (if x < y { x } else { y }).to_bits());
        }
    }

    #[test]
    fn each_lane_is_the_scalar_operation() {
        each_lane_is_the_scalar_operation_in::<Portable>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_vector_forms_give_each_lane_the_scalar_bits() {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2() {
            each_lane_is_the_scalar_operation_in::<Avx2>();
        }
        #[target_feature(enable = "avx512f")]
        unsafe fn avx512() {
            each_lane_is_the_scalar_operation_in::<Avx512>();
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            unsafe { avx2() }
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F.
            unsafe { avx512() }
        }
    }
}
