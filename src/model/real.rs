//! The number type the right-hand side is written over.
//!
//! The model equations are written once, generic over [`Real`]: `f64` for the reference,
//! `f32` for the twin of the GPU kernel, and [`Dual`] (forward-mode derivatives) for the exact
//! Jacobian used by the static equilibrium and the modal analysis. Every operation the model
//! needs is branch-free (`max` instead of `if`), so a SIMD lane type can implement it too.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// A real scalar (or lane of scalars) the model can be evaluated in.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    fn from_f64(x: f64) -> Self;
    fn sqrt(self) -> Self;
    /// `max(self, other)`; for duals the derivative of the larger argument.
    fn max(self, other: Self) -> Self;
    /// `min(self, other)`, the counterpart of [`Real::max`].
    fn min(self, other: Self) -> Self;
    fn abs(self) -> Self;
    /// `self` with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// `max(self, 0)^{3/2}`, the Hertz contact law, branch-free (a branch on the sign
    /// measured slower in RK4: the loaded set of balls changes as the cage turns).
    #[inline(always)]
    fn pow_3_2_positive(self) -> Self {
        let d = self.max(Self::zero());
        d * d.sqrt()
    }
}

impl Real for f64 {
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // Written as a comparison (not f64::max) so the result matches the WGSL `max`
        // on finite inputs and propagates NaN from `self`.
        if self > other { self } else { other }
    }
}

impl Real for f32 {
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f32::copysign(self, sign)
    }
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other { self } else { other }
    }
}

/// Number of independent variables a [`Dual`] carries derivatives for (the 32 states).
pub const DUAL_DIM: usize = 32;

/// A forward-mode dual number: a value and its gradient with respect to `N` variables.
/// [`Dual`] carries the 32 states; `DualN<1>` one directional derivative (a model file's
/// Jacobian column by column, any size).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DualN<const N: usize> {
    pub value: f64,
    pub grad: [f64; N],
}

/// The dual of the 32 states.
pub type Dual = DualN<DUAL_DIM>;

impl<const N: usize> DualN<N> {
    pub fn constant(value: f64) -> Self {
        DualN {
            value,
            grad: [0.0; N],
        }
    }
    /// The independent variable number `index` with the given value.
    pub fn variable(value: f64, index: usize) -> Self {
        let mut d = Self::constant(value);
        d.grad[index] = 1.0;
        d
    }
    fn map_grad(self, scale: f64) -> [f64; N] {
        let mut g = self.grad;
        g.iter_mut().for_each(|x| *x *= scale);
        g
    }
}

impl<const N: usize> Add for DualN<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.value += o.value;
        self.grad.iter_mut().zip(o.grad).for_each(|(a, b)| *a += b);
        self
    }
}
impl<const N: usize> Sub for DualN<N> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.value -= o.value;
        self.grad.iter_mut().zip(o.grad).for_each(|(a, b)| *a -= b);
        self
    }
}
impl<const N: usize> Mul for DualN<N> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut grad = [0.0; N];
        for (i, g) in grad.iter_mut().enumerate() {
            *g = self.grad[i] * o.value + self.value * o.grad[i];
        }
        DualN {
            value: self.value * o.value,
            grad,
        }
    }
}
impl<const N: usize> Div for DualN<N> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.value;
        let value = self.value * inv;
        let mut grad = [0.0; N];
        for (i, g) in grad.iter_mut().enumerate() {
            *g = (self.grad[i] - value * o.grad[i]) * inv;
        }
        DualN { value, grad }
    }
}
impl<const N: usize> Neg for DualN<N> {
    type Output = Self;
    fn neg(self) -> Self {
        DualN {
            value: -self.value,
            grad: self.map_grad(-1.0),
        }
    }
}
impl<const N: usize> AddAssign for DualN<N> {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const N: usize> SubAssign for DualN<N> {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const N: usize> Real for DualN<N> {
    fn min(self, other: Self) -> Self {
        if self.value < other.value {
            self
        } else {
            other
        }
    }
    fn abs(self) -> Self {
        if self.value < 0.0 { -self } else { self }
    }
    fn copysign(self, sign: Self) -> Self {
        if (self.value < 0.0) != (sign.value < 0.0) {
            -self
        } else {
            self
        }
    }
    fn from_f64(x: f64) -> Self {
        Self::constant(x)
    }
    fn sqrt(self) -> Self {
        let value = self.value.sqrt();
        // d sqrt(x) = dx / (2 sqrt x); at x = 0 only reached with a zero gradient (max(δ,0)).
        let scale = if value > 0.0 { 0.5 / value } else { 0.0 };
        DualN {
            value,
            grad: self.map_grad(scale),
        }
    }
    fn max(self, other: Self) -> Self {
        if self.value > other.value {
            self
        } else {
            other
        }
    }
}

/// A pack of independent instances evaluated together, one per lane: the plain scalars (one
/// lane) and the `wide` SIMD vectors. Every lane computes bit for bit what the scalar type
/// [`Lanes::Scalar`] computes alone, so results do not depend on how instances are packed.
pub trait Lanes: Real {
    /// The number type of one lane.
    type Scalar: Real + PartialOrd + Into<f64>;
    /// Instances per value.
    const LANES: usize;
    /// The lanes from their scalars.
    fn from_scalars(lane: impl Fn(usize) -> Self::Scalar) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> Self::Scalar;
    /// Lane by lane, `a` where `pick_a(lane)` and `b` elsewhere.
    #[inline(always)]
    fn choose(a: Self, b: Self, pick_a: impl Fn(usize) -> bool) -> Self {
        Self::from_scalars(|i| if pick_a(i) { a.lane(i) } else { b.lane(i) })
    }
}

macro_rules! scalar_lanes {
    ($t:ty) => {
        impl Lanes for $t {
            type Scalar = $t;
            const LANES: usize = 1;
            #[inline(always)]
            fn from_scalars(lane: impl Fn(usize) -> $t) -> Self {
                lane(0)
            }
            #[inline(always)]
            fn lane(self, _i: usize) -> $t {
                self
            }
        }
    };
}
scalar_lanes!(f32);
scalar_lanes!(f64);

/// SIMD lanes with the scalar semantics lane by lane: `max`/`min` are the comparisons of
/// [`Real::max`] for f32 and f64 (the platform's vector max differs on NaN on some targets).
macro_rules! simd_lanes {
    ($t:ty, $scalar:ty, $n:expr) => {
        impl Real for $t {
            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                <$t>::splat(x as $scalar)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                self.simd_gt(other).select(self, other)
            }
            #[inline(always)]
            fn min(self, other: Self) -> Self {
                self.simd_lt(other).select(self, other)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn copysign(self, sign: Self) -> Self {
                let mask = <$t>::splat(-0.0);
                (self & !mask) | (sign & mask)
            }
        }
        impl Lanes for $t {
            type Scalar = $scalar;
            const LANES: usize = $n;
            #[inline(always)]
            fn from_scalars(lane: impl Fn(usize) -> $scalar) -> Self {
                <$t>::new(std::array::from_fn(lane))
            }
            #[inline(always)]
            fn lane(self, i: usize) -> $scalar {
                self.to_array()[i]
            }
        }
    };
}
simd_lanes!(wide::f32x8, f32, 8);
simd_lanes!(wide::f64x4, f64, 4);
