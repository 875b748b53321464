//! `Pair`: two f64 lanes for two chains computed side by side (see `psu6_codegen::lanes`), one
//! SSE2 register on x86-64 and a plain array elsewhere. Every operation is the exact IEEE one of
//! each lane, so paired code gives the numbers of one-lane code bit for bit.

use core::ops::{Add, Div, Mul, Neg, Sub};

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod lanes {
    use core::arch::x86_64::*;

    /// Two f64 lanes in one SSE2 register.
    #[derive(Clone, Copy)]
    pub struct Lanes(pub(super) __m128d);

    // SAFETY (every `unsafe` below): SSE2 is enabled (cfg above); the intrinsics only compute.
    impl Lanes {
        #[inline(always)]
        pub fn new(low: f64, high: f64) -> Lanes {
            Lanes(unsafe { _mm_set_pd(high, low) })
        }
        #[inline(always)]
        pub fn low(self) -> f64 {
            unsafe { _mm_cvtsd_f64(self.0) }
        }
        #[inline(always)]
        pub fn high(self) -> f64 {
            unsafe { _mm_cvtsd_f64(_mm_unpackhi_pd(self.0, self.0)) }
        }
        #[inline(always)]
        pub fn splat(value: f64) -> Lanes {
            Lanes(unsafe { _mm_set1_pd(value) })
        }
        #[inline(always)]
        pub fn sqrt(self) -> Lanes {
            Lanes(unsafe { _mm_sqrt_pd(self.0) })
        }
        /// Flips the sign bits: exactly −x, zeros and NaNs included.
        #[inline(always)]
        pub fn neg(self) -> Lanes {
            Lanes(unsafe { _mm_xor_pd(self.0, _mm_set1_pd(-0.0)) })
        }
        #[inline(always)]
        pub fn add(self, other: Lanes) -> Lanes {
            Lanes(unsafe { _mm_add_pd(self.0, other.0) })
        }
        #[inline(always)]
        pub fn sub(self, other: Lanes) -> Lanes {
            Lanes(unsafe { _mm_sub_pd(self.0, other.0) })
        }
        #[inline(always)]
        pub fn mul(self, other: Lanes) -> Lanes {
            Lanes(unsafe { _mm_mul_pd(self.0, other.0) })
        }
        #[inline(always)]
        pub fn div(self, other: Lanes) -> Lanes {
            Lanes(unsafe { _mm_div_pd(self.0, other.0) })
        }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
mod lanes {
    /// Two f64 lanes.
    #[derive(Clone, Copy)]
    pub struct Lanes([f64; 2]);

    impl Lanes {
        #[inline(always)]
        pub fn new(low: f64, high: f64) -> Lanes {
            Lanes([low, high])
        }
        #[inline(always)]
        pub fn low(self) -> f64 {
            self.0[0]
        }
        #[inline(always)]
        pub fn high(self) -> f64 {
            self.0[1]
        }
        #[inline(always)]
        pub fn splat(value: f64) -> Lanes {
            Lanes([value, value])
        }
        #[inline(always)]
        fn map(self, f: impl Fn(f64) -> f64) -> Lanes {
            Lanes([f(self.0[0]), f(self.0[1])])
        }
        #[inline(always)]
        fn zip(self, other: Lanes, f: impl Fn(f64, f64) -> f64) -> Lanes {
            Lanes([f(self.0[0], other.0[0]), f(self.0[1], other.0[1])])
        }
        #[inline(always)]
        pub fn sqrt(self) -> Lanes {
            self.map(f64::sqrt)
        }
        #[inline(always)]
        pub fn neg(self) -> Lanes {
            self.map(|x| -x)
        }
        #[inline(always)]
        pub fn add(self, other: Lanes) -> Lanes {
            self.zip(other, |a, b| a + b)
        }
        #[inline(always)]
        pub fn sub(self, other: Lanes) -> Lanes {
            self.zip(other, |a, b| a - b)
        }
        #[inline(always)]
        pub fn mul(self, other: Lanes) -> Lanes {
            self.zip(other, |a, b| a * b)
        }
        #[inline(always)]
        pub fn div(self, other: Lanes) -> Lanes {
            self.zip(other, |a, b| a / b)
        }
    }
}

/// Two f64 lanes: lane 0 (`low`) and lane 1 (`high`).
#[derive(Clone, Copy)]
pub struct Pair(lanes::Lanes);

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
impl Pair {
    /// The pair in an SSE2 register (half of a quad's AVX one).
    #[inline(always)]
    pub(crate) fn from_register(register: core::arch::x86_64::__m128d) -> Pair {
        Pair(lanes::Lanes(register))
    }
}

impl Pair {
    #[inline(always)]
    pub fn new(low: f64, high: f64) -> Pair {
        Pair(lanes::Lanes::new(low, high))
    }

    /// The same value in both lanes.
    #[inline(always)]
    pub fn splat(value: f64) -> Pair {
        Pair(lanes::Lanes::splat(value))
    }

    #[inline(always)]
    pub fn low(self) -> f64 {
        self.0.low()
    }

    #[inline(always)]
    pub fn high(self) -> f64 {
        self.0.high()
    }

    #[inline(always)]
    pub fn sqrt(self) -> Pair {
        Pair(self.0.sqrt())
    }
}

impl core::fmt::Debug for Pair {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Pair({:?}, {:?})", self.low(), self.high())
    }
}

impl Neg for Pair {
    type Output = Pair;
    #[inline(always)]
    fn neg(self) -> Pair {
        Pair(self.0.neg())
    }
}

macro_rules! binary {
    ($($trait:ident $method:ident),*) => {$(
        impl $trait for Pair {
            type Output = Pair;
            #[inline(always)]
            fn $method(self, other: Pair) -> Pair {
                Pair(self.0.$method(other.0))
            }
        }
    )*};
}
binary!(Add add, Sub sub, Mul mul, Div div);

#[cfg(test)]
mod tests {
    use super::Pair;

    /// Bits, every NaN as one (NaN payloads are not part of the contract).
    fn bits(p: Pair) -> [u64; 2] {
        [same(p.low()), same(p.high())]
    }

    fn same(x: f64) -> u64 {
        if x.is_nan() {
            u64::MAX
        } else {
            x.to_bits()
        }
    }

    const VALUES: [f64; 9] = [0.0, -0.0, 1.0, -3.5, 1e-310, 1.7e308, f64::INFINITY, f64::NAN, 0.1];

    #[test]
    fn every_operation_is_the_scalar_one_in_each_lane() {
        for a in VALUES {
            for b in VALUES {
                let (x, y) = (Pair::new(a, b), Pair::new(b, a));
                let each = |f: fn(f64, f64) -> f64| [same(f(a, b)), same(f(b, a))];
                assert_eq!(bits(x + y), each(|p, q| p + q));
                assert_eq!(bits(x - y), each(|p, q| p - q));
                assert_eq!(bits(x * y), each(|p, q| p * q));
                assert_eq!(bits(x / y), each(|p, q| p / q));
                assert_eq!(bits(-x), [same(-a), same(-b)]);
                assert_eq!(bits(x.sqrt()), [same(a.sqrt()), same(b.sqrt())]);
            }
        }
    }

    #[test]
    fn lanes_keep_their_order() {
        let p = Pair::new(1.0, 2.0);
        assert_eq!((p.low(), p.high()), (1.0, 2.0));
        assert_eq!(bits(Pair::splat(-0.0)), [(-0.0f64).to_bits(); 2]);
        assert_eq!(format!("{p:?}"), "Pair(1.0, 2.0)");
    }
}
