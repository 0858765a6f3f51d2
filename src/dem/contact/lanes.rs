//! Several pairs at once: the number type the damper kernels are written in
//! ([`Real`]), for one pair (`f64`) or for [`LANES`] pairs side by side ([`Lanes`]).
//!
//! The damper sweep is a chain of dependent operations per pair (a square root
//! and a division for the normal, another pair at the rolling cap), about 200
//! cycles long, and a pair's instructions nearly fill the processor's window:
//! one pair at a time, the sweep waits on that chain. Pairs that share no
//! grain can be solved together (their result does not depend on their
//! order), so the sweep takes them [`LANES`] at a time: the chains run side by
//! side, and the compiler can put the lanes into vector registers. Eight lanes
//! are two AVX2 registers per number: two independent chains interleaved,
//! which fills the window that one register's chain leaves idle (measured
//! faster than four lanes, docs/benchmarks.md).
//!
//! The kernels are written once, generic over [`Real`]: every lane performs
//! exactly the operations of the scalar kernel, in the same order, and a
//! branch of the scalar kernel becomes a [`Real::select`] of the same
//! condition, so a lane's result is the scalar result to the bit (tests below
//! and in `implicit`).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Pairs side by side in the sweep and the force loop.
pub const LANES: usize = 8;

/// A number the kernels compute in: `f64`, or one `f64` per lane.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// The result of a comparison (`bool`, or one per lane).
    type Mask: Copy + std::ops::BitAnd<Output = Self::Mask> + std::ops::BitOr<Output = Self::Mask> + std::ops::Not<Output = Self::Mask>;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `f64::max` in every lane.
    fn max(self, o: Self) -> Self;
    /// `f64::min` in every lane.
    fn min(self, o: Self) -> Self;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn ne(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b` (lane by lane).
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// One `f64` per lane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(align(32))]
pub struct Lanes(pub [f64; LANES]);

/// One truth value per lane, as a vector comparison leaves it: every bit of a
/// lane set (true) or clear (false), so that comparisons, `&`, `|`, `!` and
/// [`Real::select`] can stay in vector registers (measured against a `bool`
/// per lane: no faster by itself, docs/benchmarks.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(align(32))]
pub struct LaneMask([u64; LANES]);

impl LaneMask {
    #[inline(always)]
    pub fn from_bools(b: [bool; LANES]) -> Self {
        LaneMask(b.map(|x| (x as u64).wrapping_neg()))
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().fold(0, |a, &b| a | b) != 0
    }
}

macro_rules! lanes_binary {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                Lanes(r)
            }
        }
    };
}
lanes_binary!(Add, add, +);
lanes_binary!(Sub, sub, -);
lanes_binary!(Mul, mul, *);
lanes_binary!(Div, div, /);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        Lanes(self.0.map(|x| -x))
    }
}

macro_rules! mask_binary {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for LaneMask {
            type Output = LaneMask;
            #[inline(always)]
            fn $f(self, o: LaneMask) -> LaneMask {
                let mut r = [0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                LaneMask(r)
            }
        }
    };
}
mask_binary!(BitAnd, bitand, &);
mask_binary!(BitOr, bitor, |);

impl std::ops::Not for LaneMask {
    type Output = LaneMask;
    #[inline(always)]
    fn not(self) -> LaneMask {
        LaneMask(self.0.map(|b| !b))
    }
}

impl Lanes {
    #[inline(always)]
    fn zip(self, o: Lanes, f: impl Fn(f64, f64) -> f64) -> Lanes {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f(self.0[l], o.0[l]);
        }
        Lanes(r)
    }
    #[inline(always)]
    fn test(self, o: Lanes, f: impl Fn(f64, f64) -> bool) -> LaneMask {
        let mut r = [0; LANES];
        for l in 0..LANES {
            r[l] = (f(self.0[l], o.0[l]) as u64).wrapping_neg();
        }
        LaneMask(r)
    }
}

impl Real for Lanes {
    type Mask = LaneMask;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask {
        self.test(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask {
        self.test(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask {
        self.test(o, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask {
        self.test(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> LaneMask {
        self.test(o, |a, b| a != b)
    }
    #[inline(always)]
    fn select(m: LaneMask, a: Self, b: Self) -> Self {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            // the bits of a where m, of b elsewhere: what `if m { a } else { b }` gives
            r[l] = f64::from_bits((a.0[l].to_bits() & m.0[l]) | (b.0[l].to_bits() & !m.0[l]));
        }
        Lanes(r)
    }
}

/// A vector of three [`Real`]s.
pub type R3<R> = [R; 3];

#[inline(always)]
pub fn dot<R: Real>(a: R3<R>, b: R3<R>) -> R {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub fn cross<R: Real>(a: R3<R>, b: R3<R>) -> R3<R> {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// `a` where `m`, else `b`, component by component.
#[inline(always)]
pub fn select3<R: Real>(m: R::Mask, a: R3<R>, b: R3<R>) -> R3<R> {
    [R::select(m, a[0], b[0]), R::select(m, a[1], b[1]), R::select(m, a[2], b[2])]
}

/// Lane `l` of a lane vector.
#[inline(always)]
pub fn lane3(v: &R3<Lanes>, l: usize) -> [f64; 3] {
    [v[0].0[l], v[1].0[l], v[2].0[l]]
}

/// Puts `x` into lane `l` of a lane vector.
#[inline(always)]
pub fn set_lane3(v: &mut R3<Lanes>, l: usize, x: [f64; 3]) {
    for c in 0..3 {
        v[c].0[l] = x[c];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_lane_operation_is_the_scalar_one() {
        // the same bits; a NaN only as a NaN (its sign is not specified; a NaN
        // in a used lane stops the DEM anyway)
        #[track_caller]
        fn same(a: f64, b: f64) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{a:e} against {b:e}");
        }
        let a = Lanes([1.5, -2.0, 0.0, f64::INFINITY, 1.0, 2.0, 3.0, 4.0][..LANES].try_into().unwrap());
        let b = Lanes([0.25, 3.0, -0.0, 2.0, -1.0, 2.0, f64::NAN, 0.5][..LANES].try_into().unwrap());
        let (a, b) = std::hint::black_box((a, b));
        for l in 0..LANES {
            // (black boxes: both sides at run time, as in the kernels; a constant folded at
            // compile time may pick the other zero of min(0, -0))
            let (x, y) = std::hint::black_box((a.0[l], b.0[l]));
            same((a + b).0[l], x + y);
            same((a - b).0[l], x - y);
            same((a * b).0[l], x * y);
            same((a / b).0[l], x / y);
            same((-a).0[l], -x);
            same(b.abs().0[l], y.abs());
            same(a.max(b).0[l], x.max(y));
            same(a.min(b).0[l], x.min(y));
            assert_eq!(a.gt(b).lane(l), x > y);
            assert_eq!(a.le(b).lane(l), x <= y);
            assert_eq!(a.ne(b).lane(l), x != y);
            assert_eq!(a.ge(b).lane(l), x >= y);
            assert_eq!(a.lt(b).lane(l), x < y);
            assert_eq!((a.gt(b) & a.ne(b)).lane(l), a.gt(b).lane(l) && a.ne(b).lane(l));
            assert_eq!((a.gt(b) | a.lt(b)).lane(l), a.gt(b).lane(l) || a.lt(b).lane(l));
            assert_eq!((!a.gt(b)).lane(l), !a.gt(b).lane(l));
            same(Lanes::select(a.gt(b), a, b).0[l], if x > y { x } else { y });
        }
        assert_eq!(Lanes::splat(9.0).sqrt(), Lanes::splat(3.0));
        assert!(a.gt(b).any() && !a.gt(Lanes::splat(f64::INFINITY)).any());
    }
}
