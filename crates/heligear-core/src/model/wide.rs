//! `L` doubles operated on together: the number type the force law is
//! written in, so that one formula serves one case (`L = 1`) and the lanes
//! of a batch.
//!
//! Every operation is a loop over the lanes of exactly one IEEE operation
//! per lane (no fused multiply-add, no reassociation), which the compiler
//! turns into vector instructions; each lane of a result has the bits the
//! scalar operation gives.

// Lane loops index several arrays with the same lane `l`: the form the
// vectoriser reads best.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// `L` doubles, one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Wide<const L: usize>(pub [f64; L]);

/// The lanes of a comparison.
pub type Mask<const L: usize> = [bool; L];

impl<const L: usize> Wide<L> {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Wide([v; L])
    }

    /// `self > o`, per lane.
    #[inline(always)]
    pub fn gt(self, o: Self) -> Mask<L> {
        let mut m = [false; L];
        for l in 0..L {
            m[l] = self.0[l] > o.0[l];
        }
        m
    }

    /// `self < o`, per lane.
    #[inline(always)]
    pub fn lt(self, o: Self) -> Mask<L> {
        let mut m = [false; L];
        for l in 0..L {
            m[l] = self.0[l] < o.0[l];
        }
        m
    }

    /// `self != o`, per lane.
    #[inline(always)]
    pub fn ne(self, o: Self) -> Mask<L> {
        let mut m = [false; L];
        for l in 0..L {
            m[l] = self.0[l] != o.0[l];
        }
        m
    }

    /// `a` where `m`, else `b`, per lane.
    #[inline(always)]
    pub fn select(m: Mask<L>, a: Self, b: Self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = if m[l] { a.0[l] } else { b.0[l] };
        }
        Wide(out)
    }
}

macro_rules! binary {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:tt) => {
        impl<const L: usize> $trait for Wide<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                let mut out = [0.0; L];
                for l in 0..L {
                    out[l] = self.0[l] $op o.0[l];
                }
                Wide(out)
            }
        }
        impl<const L: usize> $assign for Wide<L> {
            #[inline(always)]
            fn $assign_method(&mut self, o: Self) {
                for l in 0..L {
                    self.0[l] = self.0[l] $op o.0[l];
                }
            }
        }
    };
}

binary!(Add, add, AddAssign, add_assign, +);
binary!(Sub, sub, SubAssign, sub_assign, -);

impl<const L: usize> Mul for Wide<L> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = self.0[l] * o.0[l];
        }
        Wide(out)
    }
}

impl<const L: usize> Neg for Wide<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut out = [0.0; L];
        for l in 0..L {
            out[l] = -self.0[l];
        }
        Wide(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_is_the_scalar_operation() {
        let a = Wide([1.5, -0.0, f64::NAN, 3.0]);
        let b = Wide([0.25, 0.0, 1.0, -3.0]);
        assert_eq!((a + b).0[0], 1.75);
        assert_eq!((a - b).0[3], 6.0);
        assert_eq!((a * b).0[3], -9.0);
        assert!((-a).0[1].is_sign_positive());
        assert_eq!(a.gt(b), [true, false, false, true]);
        assert_eq!(a.ne(b), [true, false, true, true]);
        let s = Wide::select(a.lt(b), a, b);
        assert_eq!(s.0, [0.25, 0.0, 1.0, -3.0]);
    }
}
