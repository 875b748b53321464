//! `Quad`: four f64 lanes, two matched pairs of chains side by side (see `psu6_codegen::lanes`).
//! Generated code is generic over it: the baseline build computes a quad as two [`Pair`]s
//! ([`PairOfPairs`]), the AVX build in one 256-bit register ([`AvxQuad`]). Every operation is
//! the exact IEEE one of each lane, so quads give the numbers of one-lane code bit for bit.

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::Pair;

/// Four lanes: lanes 0 and 1 are the low pair, 2 and 3 the high one. Values are made from
/// another value of the type (`maker`), so that one kind can exist only where its instructions
/// run (an [`AvxQuad`] needs an unsafe first one).
pub trait Quad:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    fn four(self, lanes: [f64; 4]) -> Self;
    fn splat(self, value: f64) -> Self;
    fn low(self) -> Pair;
    fn high(self) -> Pair;
    fn sqrt(self) -> Self;
}

/// Two [`Pair`]s: the baseline build's quad.
#[derive(Clone, Copy, Debug)]
pub struct PairOfPairs(Pair, Pair);

impl PairOfPairs {
    /// A value to make others from.
    #[inline(always)]
    pub fn maker() -> PairOfPairs {
        PairOfPairs(Pair::splat(0.0), Pair::splat(0.0))
    }
}

impl Quad for PairOfPairs {
    #[inline(always)]
    fn four(self, [a, b, c, d]: [f64; 4]) -> PairOfPairs {
        PairOfPairs(Pair::new(a, b), Pair::new(c, d))
    }
    #[inline(always)]
    fn splat(self, value: f64) -> PairOfPairs {
        PairOfPairs(Pair::splat(value), Pair::splat(value))
    }
    #[inline(always)]
    fn low(self) -> Pair {
        self.0
    }
    #[inline(always)]
    fn high(self) -> Pair {
        self.1
    }
    #[inline(always)]
    fn sqrt(self) -> PairOfPairs {
        PairOfPairs(self.0.sqrt(), self.1.sqrt())
    }
}

impl Neg for PairOfPairs {
    type Output = PairOfPairs;
    #[inline(always)]
    fn neg(self) -> PairOfPairs {
        PairOfPairs(-self.0, -self.1)
    }
}

macro_rules! binary {
    ($type:ident: $($trait:ident $method:ident),*) => {$(
        impl $trait for $type {
            type Output = $type;
            #[inline(always)]
            fn $method(self, other: $type) -> $type {
                $type(self.0.$method(other.0), self.1.$method(other.1))
            }
        }
    )*};
}
binary!(PairOfPairs: Add add, Sub sub, Mul mul, Div div);

#[cfg(target_arch = "x86_64")]
pub use avx::AvxQuad;

#[cfg(target_arch = "x86_64")]
mod avx {
    use core::arch::x86_64::*;
    use core::ops::{Add, Div, Mul, Neg, Sub};

    use super::Quad;
    use crate::Pair;

    /// One 256-bit AVX register. There is one only where the CPU runs AVX: the first is made by
    /// the unsafe [`AvxQuad::maker`], the others from it. Its operations are inlined into the
    /// AVX builds of the generated functions, which are the only code that holds one.
    #[derive(Clone, Copy, Debug)]
    pub struct AvxQuad(__m256d);

    impl AvxQuad {
        /// A value to make others from.
        ///
        /// # Safety
        /// The CPU runs AVX.
        #[inline(always)]
        pub unsafe fn maker() -> AvxQuad {
            AvxQuad(unsafe { _mm256_setzero_pd() })
        }
    }

    // SAFETY (every `unsafe` below): an AvxQuad exists only where the CPU runs AVX (see
    // `maker`); the intrinsics only compute.
    impl Quad for AvxQuad {
        #[inline(always)]
        fn four(self, [a, b, c, d]: [f64; 4]) -> AvxQuad {
            AvxQuad(unsafe { _mm256_set_pd(d, c, b, a) })
        }
        #[inline(always)]
        fn splat(self, value: f64) -> AvxQuad {
            AvxQuad(unsafe { _mm256_set1_pd(value) })
        }
        #[inline(always)]
        fn low(self) -> Pair {
            Pair::from_register(unsafe { _mm256_castpd256_pd128(self.0) })
        }
        #[inline(always)]
        fn high(self) -> Pair {
            Pair::from_register(unsafe { _mm256_extractf128_pd::<1>(self.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> AvxQuad {
            AvxQuad(unsafe { _mm256_sqrt_pd(self.0) })
        }
    }

    impl Neg for AvxQuad {
        type Output = AvxQuad;
        /// Flips the sign bits: exactly −x, zeros and NaNs included.
        #[inline(always)]
        fn neg(self) -> AvxQuad {
            AvxQuad(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    macro_rules! binary {
        ($($trait:ident $method:ident $intrinsic:ident),*) => {$(
            impl $trait for AvxQuad {
                type Output = AvxQuad;
                #[inline(always)]
                fn $method(self, other: AvxQuad) -> AvxQuad {
                    AvxQuad(unsafe { $intrinsic(self.0, other.0) })
                }
            }
        )*};
    }
    binary!(Add add _mm256_add_pd, Sub sub _mm256_sub_pd, Mul mul _mm256_mul_pd, Div div _mm256_div_pd);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(x: f64) -> u64 {
        if x.is_nan() {
            u64::MAX
        } else {
            x.to_bits()
        }
    }

    fn bits<Q: Quad>(q: Q) -> [u64; 4] {
        let (low, high) = (q.low(), q.high());
        [low.low(), low.high(), high.low(), high.high()].map(same)
    }

    const VALUES: [f64; 9] = [0.0, -0.0, 1.0, -3.5, 1e-310, 1.7e308, f64::INFINITY, f64::NAN, 0.1];

    fn each_lane_is_the_scalar_operation<Q: Quad>(maker: Q) {
        for (k, a) in VALUES.into_iter().enumerate() {
            for b in VALUES {
                let (c, d) = (VALUES[(k + 3) % 9], VALUES[(k + 5) % 9]);
                let (x, y) = (maker.four([a, b, c, d]), maker.four([b, a, d, c]));
                let each = |f: fn(f64, f64) -> f64| [f(a, b), f(b, a), f(c, d), f(d, c)].map(same);
                assert_eq!(bits(x + y), each(|p, q| p + q));
                assert_eq!(bits(x - y), each(|p, q| p - q));
                assert_eq!(bits(x * y), each(|p, q| p * q));
                assert_eq!(bits(x / y), each(|p, q| p / q));
                assert_eq!(bits(-x), [-a, -b, -c, -d].map(same));
                assert_eq!(bits(x.sqrt()), [a.sqrt(), b.sqrt(), c.sqrt(), d.sqrt()].map(same));
                assert_eq!(bits(maker.splat(a)), [a; 4].map(same));
            }
        }
    }

    #[test]
    fn every_operation_is_the_scalar_one_in_each_lane_of_two_pairs() {
        each_lane_is_the_scalar_operation(PairOfPairs::maker());
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn every_operation_is_the_scalar_one_in_each_lane_of_an_avx_register() {
        if crate::avx() {
            #[target_feature(enable = "avx")]
            unsafe fn check() {
                each_lane_is_the_scalar_operation(unsafe { AvxQuad::maker() });
            }
            unsafe { check() };
        }
    }
}
