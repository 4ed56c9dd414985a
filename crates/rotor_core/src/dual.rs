//! Forward-mode dual numbers for the exact Jacobians of the built-in models.
//!
//! A [`Dual<N>`] carries a value and its derivatives along N directions,
//! a + Σ_k a'_k ε_k with ε_j ε_k = 0, so that evaluating a right-hand side written once over the
//! [`Scalar`] trait at dual arguments seeded with the identity returns f and ∂f/∂(seeded inputs)
//! exactly (to round-off), with no step to choose. It is hand-written (a few lines) rather than
//! taken from the `num-dual` crate, which needs a newer Rust than this workspace's 1.85 and pulls
//! in nalgebra; N is a compile-time constant so the derivative parts live on the stack and the
//! loops unroll.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The arithmetic a right-hand side written once for `f64` and for [`Dual`] needs.
///
/// Generic code also needs the mixed operations with `f64` on the left; write them as the bound
/// `where f64: Add<T, Output = T> + Sub<T, Output = T> + Mul<T, Output = T>`.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + From<f64>
{
    /// self^n for an integer n.
    fn powi(self, n: i32) -> Self;
    /// The value part (the number itself for `f64`).
    fn value(self) -> f64;
}

impl Scalar for f64 {
    #[inline(always)]
    fn powi(self, n: i32) -> f64 {
        f64::powi(self, n)
    }
    #[inline(always)]
    fn value(self) -> f64 {
        self
    }
}

/// A dual number with N derivative directions: `re + Σ eps[k] ε_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives along the N directions.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (zero derivatives).
    #[inline(always)]
    pub fn constant(re: f64) -> Self {
        Dual { re, eps: [0.0; N] }
    }
    /// The k-th independent variable with value `re` (derivative 1 along direction k).
    #[inline(always)]
    pub fn variable(re: f64, k: usize) -> Self {
        let mut eps = [0.0; N];
        eps[k] = 1.0;
        Dual { re, eps }
    }
}

impl<const N: usize> From<f64> for Dual<N> {
    #[inline(always)]
    fn from(re: f64) -> Self {
        Dual::constant(re)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for k in 0..N {
            self.eps[k] += o.eps[k];
        }
        self
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for k in 0..N {
            self.eps[k] -= o.eps[k];
        }
        self
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    /// The product rule: (a + a'ε)(b + b'ε) = ab + (a b' + b a')ε.
    #[inline(always)]
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Self) -> Self {
        let eps = std::array::from_fn(|k| self.re * o.eps[k] + o.re * self.eps[k]);
        Dual { re: self.re * o.re, eps }
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(mut self) -> Self {
        self.re = -self.re;
        for k in 0..N {
            self.eps[k] = -self.eps[k];
        }
        self
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, o: f64) -> Self {
        self.re *= o;
        for k in 0..N {
            self.eps[k] *= o;
        }
        self
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}
impl<const N: usize> Add<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline(always)]
    fn add(self, o: Dual<N>) -> Dual<N> {
        o + self
    }
}
impl<const N: usize> Sub<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline(always)]
    fn sub(self, o: Dual<N>) -> Dual<N> {
        -o + self
    }
}
impl<const N: usize> Mul<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline(always)]
    fn mul(self, o: Dual<N>) -> Dual<N> {
        o * self
    }
}
impl<const N: usize> AddAssign for Dual<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const N: usize> SubAssign for Dual<N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<const N: usize> MulAssign for Dual<N> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Dual::constant(1.0),
            1 => self,
            2 => self * self,
            _ => {
                // d(a^n) = n a^(n−1) da
                let d = f64::from(n) * self.re.powi(n - 1);
                let mut eps = self.eps;
                for e in eps.iter_mut() {
                    *e *= d;
                }
                Dual { re: self.re.powi(n), eps }
            }
        }
    }
    #[inline(always)]
    fn value(self) -> f64 {
        self.re
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly<T: Scalar>(x: T, y: T) -> T
    where
        f64: Add<T, Output = T> + Sub<T, Output = T> + Mul<T, Output = T>,
    {
        // f = 3x²y − x/2 + 1 − y³ + 2
        3.0 * x.powi(2) * y - x / 2.0 + 1.0 - y.powi(3) + 2.0 - (0.5 - x) * 0.0
    }

    #[test]
    fn derivatives_of_a_polynomial_are_exact() {
        let (x, y) = (0.7, -1.3);
        let f = poly(Dual::<2>::variable(x, 0), Dual::<2>::variable(y, 1));
        assert_eq!(f.re, poly(x, y));
        assert!((f.eps[0] - (6.0 * x * y - 0.5)).abs() < 1e-15);
        assert!((f.eps[1] - (3.0 * x * x - 3.0 * y * y)).abs() < 1e-15);
        let z = Dual::<1>::variable(2.0, 0).powi(-1);
        assert!((z.re - 0.5).abs() < 1e-16 && (z.eps[0] + 0.25).abs() < 1e-16);
    }
}
