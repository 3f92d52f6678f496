//! Numbers for formulas evaluated on several independent systems at once.
//!
//! A formula written once over [`Lanes`] runs on `f64` (one system) or on [`F4`] (four
//! systems, component by component: the compiler turns its operations into packed SIMD
//! instructions, and four chains of square roots and divisions overlap instead of each
//! waiting for the last). Each lane of an `F4` result is exactly what the `f64` formula
//! gives for that lane's inputs, bit for bit: every operation is the same IEEE operation on
//! the same operands, in the same order.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number type the lane formulas are written over: `f64` or [`F4`], with `f64`
/// constants on either side of an operation.
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The square root of each lane.
    fn sqrt(self) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
}

/// Four `f64` lanes: on x86-64 two SSE2 registers (SSE2 is part of the x86-64 baseline, so
/// every x86-64 processor has it), elsewhere an array.
#[derive(Clone, Copy, Debug)]
pub(crate) struct F4(Pair);

#[cfg(target_arch = "x86_64")]
type Pair = [std::arch::x86_64::__m128d; 2];
#[cfg(not(target_arch = "x86_64"))]
type Pair = [f64; 4];

#[cfg(target_arch = "x86_64")]
mod imp {
    // SAFETY (every `unsafe` below): SSE2 is enabled on every x86-64 target, so its
    // intrinsics are always available; they only read their register arguments.
    #![allow(unused_unsafe)]
    use super::Pair;
    use std::arch::x86_64::*;

    #[inline(always)]
    pub fn from_array(v: [f64; 4]) -> Pair {
        unsafe { [_mm_set_pd(v[1], v[0]), _mm_set_pd(v[3], v[2])] }
    }
    #[inline(always)]
    pub fn to_array(p: Pair) -> [f64; 4] {
        // SAFETY: __m128d and [f64; 2] have the same size, and every bit pattern is an f64.
        unsafe { std::mem::transmute::<Pair, [f64; 4]>(p) }
    }
    #[inline(always)]
    pub fn splat(v: f64) -> Pair {
        unsafe { [_mm_set1_pd(v), _mm_set1_pd(v)] }
    }
    #[inline(always)]
    pub fn add(a: Pair, b: Pair) -> Pair {
        unsafe { [_mm_add_pd(a[0], b[0]), _mm_add_pd(a[1], b[1])] }
    }
    #[inline(always)]
    pub fn sub(a: Pair, b: Pair) -> Pair {
        unsafe { [_mm_sub_pd(a[0], b[0]), _mm_sub_pd(a[1], b[1])] }
    }
    #[inline(always)]
    pub fn mul(a: Pair, b: Pair) -> Pair {
        unsafe { [_mm_mul_pd(a[0], b[0]), _mm_mul_pd(a[1], b[1])] }
    }
    #[inline(always)]
    pub fn div(a: Pair, b: Pair) -> Pair {
        unsafe { [_mm_div_pd(a[0], b[0]), _mm_div_pd(a[1], b[1])] }
    }
    #[inline(always)]
    pub fn sqrt(a: Pair) -> Pair {
        unsafe { [_mm_sqrt_pd(a[0]), _mm_sqrt_pd(a[1])] }
    }
    #[inline(always)]
    pub fn neg(a: Pair) -> Pair {
        // The sign bit flipped, as scalar negation does (also for zeros and NaNs).
        unsafe {
            let m = _mm_set1_pd(-0.0);
            [_mm_xor_pd(a[0], m), _mm_xor_pd(a[1], m)]
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod imp {
    use super::Pair;
    #[inline(always)]
    pub fn from_array(v: [f64; 4]) -> Pair {
        v
    }
    #[inline(always)]
    pub fn to_array(p: Pair) -> [f64; 4] {
        p
    }
    #[inline(always)]
    pub fn splat(v: f64) -> Pair {
        [v; 4]
    }
    #[inline(always)]
    pub fn add(a: Pair, b: Pair) -> Pair {
        std::array::from_fn(|i| a[i] + b[i])
    }
    #[inline(always)]
    pub fn sub(a: Pair, b: Pair) -> Pair {
        std::array::from_fn(|i| a[i] - b[i])
    }
    #[inline(always)]
    pub fn mul(a: Pair, b: Pair) -> Pair {
        std::array::from_fn(|i| a[i] * b[i])
    }
    #[inline(always)]
    pub fn div(a: Pair, b: Pair) -> Pair {
        std::array::from_fn(|i| a[i] / b[i])
    }
    #[inline(always)]
    pub fn sqrt(a: Pair) -> Pair {
        a.map(f64::sqrt)
    }
    #[inline(always)]
    pub fn neg(a: Pair) -> Pair {
        a.map(|v| -v)
    }
}

impl F4 {
    /// The lanes `v`.
    #[inline(always)]
    pub fn new(v: [f64; 4]) -> F4 {
        F4(imp::from_array(v))
    }
    /// The lanes.
    #[inline(always)]
    pub fn lanes(self) -> [f64; 4] {
        imp::to_array(self.0)
    }
}

impl Lanes for F4 {
    #[inline(always)]
    fn sqrt(self) -> F4 {
        F4(imp::sqrt(self.0))
    }
}

macro_rules! lanewise {
    ($trait:ident, $f:ident) => {
        impl $trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4(imp::$f(self.0, o.0))
            }
        }
        impl $trait<f64> for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: f64) -> F4 {
                F4(imp::$f(self.0, imp::splat(o)))
            }
        }
        impl $trait<F4> for f64 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                F4(imp::$f(imp::splat(self), o.0))
            }
        }
    };
}

lanewise!(Add, add);
lanewise!(Sub, sub);
lanewise!(Mul, mul);
lanewise!(Div, div);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        F4(imp::neg(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A formula over `Lanes` using every operation, both constant sides and a square root.
    fn formula<T: Lanes>(x: T, y: T) -> T
    where
        f64: Add<T, Output = T> + Sub<T, Output = T> + Mul<T, Output = T> + Div<T, Output = T>,
    {
        let s = (1.0 + x * x).sqrt();
        -(2.0 * x - y / 3.0) / (s + 0.7) * (1.5 - y) + x * 0.1 - 4.0 / (y - 9.0)
    }

    #[test]
    fn each_lane_is_the_scalar_formula_bit_for_bit() {
        let xs = [0.3, -1.7e-3, 12.5, f64::MIN_POSITIVE];
        let ys = [2.0, 1e300, -0.0, 7.25];
        let v = formula(F4::new(xs), F4::new(ys)).lanes();
        for i in 0..4 {
            assert_eq!(v[i].to_bits(), formula(xs[i], ys[i]).to_bits(), "lane {i}");
        }
    }
}
