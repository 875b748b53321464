//! sin and cos of one angle, for the generated code. The pose angles are small, and for them
//! a polynomial costs a fraction of the standard library's range reduction and checks: the
//! angles' sines and cosines were a tenth of the elastic model's step.

use core::f64::consts::FRAC_PI_4;

/// Taylor-like minimax coefficients of sin and cos on [−π/4, π/4] (fdlibm's `__kernel_sin`
/// and `__kernel_cos`, errors below 2⁻⁵⁸ relative), as published.
#[allow(clippy::excessive_precision)]
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
#[allow(clippy::excessive_precision)]
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// 2⁻²⁷: below it x³/6 and x²/2 are under half an ulp of x and of 1.
const TINY: f64 = 1.0 / (1u64 << 27) as f64;

/// (sin x, cos x), each within one unit in the last place of the correctly rounded value (a
/// test checks it against the standard library); beyond |x| ≤ π/4, the standard library's.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let magnitude = x.abs();
    if magnitude < TINY {
        // sin x rounds to x (keeping −0) and cos x to 1.
        return (x, 1.0);
    }
    // NaN and infinities go there too.
    if magnitude > FRAC_PI_4 || magnitude.is_nan() {
        return x.sin_cos();
    }
    let z = x * x;
    let sin = x + z * x * (S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))));
    let w = z * z;
    let r = z * (C[0] + z * (C[1] + z * C[2])) + w * w * (C[3] + z * (C[4] + z * C[5]));
    // 1 − z/2 + z·r with the rounding of 1 − z/2 carried.
    let half = 0.5 * z;
    let one_minus_half = 1.0 - half;
    let cos = one_minus_half + (((1.0 - one_minus_half) - half) + z * r);
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let spacing = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
        (got - want).abs() / spacing
    }

    #[test]
    fn within_one_ulp_of_the_standard_library_and_its_own_beyond_pi_over_4() {
        // A fixed sequence over [−π/4, π/4], denser near zero (xorshift: no dependency).
        let mut next = crate::uniform_from(0x9E37_79B9_7F4A_7C15);
        let (mut worst, mut differ) = (0.0f64, 0);
        let count = 200_000;
        for k in 0..count {
            let x = (2.0 * next() - 1.0) * FRAC_PI_4 * if k % 3 == 0 { 1e-4 } else { 1.0 };
            let (s, c) = sin_cos(x);
            let (want_s, want_c) = x.sin_cos();
            worst = worst.max(ulps(s, want_s)).max(ulps(c, want_c));
            differ += usize::from(s != want_s) + usize::from(c != want_c);
            assert_eq!(sin_cos(-x), (-s, c), "odd and even at {x:e}");
        }
        assert!(worst <= 1.0, "{worst} ulp");
        // Mostly the same bits: a wrong coefficient would show in most of them.
        assert!(differ < count / 10, "{differ} of {}", 2 * count);
        for x in [0.8, -1.0, 3.0, 1e6, 1e-8, -3e-9] {
            assert_eq!(sin_cos(x), x.sin_cos(), "{x}");
        }
        for x in [f64::NAN, f64::INFINITY] {
            assert!(sin_cos(x).0.is_nan() && sin_cos(x).1.is_nan());
        }
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(1e-30), (1e-30, 1.0));
        assert_eq!(sin_cos(FRAC_PI_4).0, FRAC_PI_4.sin());
    }
}
