//! A branch-free `exp` for the soft Bellman operator's log-sum-exp, written so that loops over
//! slices vectorise. Pure IEEE-754 arithmetic (no platform libm), hence bit-reproducible across
//! machines; relative error within a few ulp of the true value on [-708, 0].
//!
//! Method: x = n ln2 + r with n = round(x / ln2) and |r| <= ln2 / 2 (Cody-Waite split of ln2
//! into a high part exact in products with n and a low correction), e^r by its degree-13 Taylor
//! polynomial (truncation error below 1e-17, evaluated by Estrin's scheme), then 2^n assembled in the exponent bits.

const LOG2E: f64 = std::f64::consts::LOG2_E;
/// ln 2 split: LN2_HI has its low mantissa bits zero, so n * LN2_HI is exact for |n| < 2^11.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Below this e^x is under 2^-1021; the result is clamped there (callers mask exact zeros).
pub const EXP_MIN_ARG: f64 = -708.0;

const INV_FACT: [f64; 14] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
];

/// sum_j c[j] x^j by Estrin's scheme: neighbouring terms paired with x, those pairs with x^2,
/// and so on (an odd one out carried up a level), so the dependency chain is logarithmic in N
/// rather than linear as in Horner's rule.
#[inline(always)]
fn estrin<const N: usize>(c: &[f64; N], x: f64) -> f64 {
    let mut terms = *c;
    let mut len = N;
    let mut power = x;
    while len > 1 {
        let half = len / 2;
        for i in 0..half {
            terms[i] = terms[2 * i] + terms[2 * i + 1] * power;
        }
        if len % 2 == 1 {
            terms[half] = terms[len - 1];
        }
        len = half + len % 2;
        power = power * power;
    }
    terms[0]
}

/// e^x for x <= 0 (inputs below -708, including -inf, give e^-708).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    // Not `clamp`: a NaN argument maps to EXP_MIN_ARG here, where `clamp` would keep it.
    #[allow(clippy::manual_clamp)]
    let x = x.max(EXP_MIN_ARG).min(0.0);
    let t = x * LOG2E + ROUNDER;
    let n = t - ROUNDER;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let p = estrin(&INV_FACT, r);
    let bits = t
        .to_bits()
        .wrapping_sub(ROUNDER.to_bits())
        .wrapping_add(1023)
        << 52;
    p * f64::from_bits(bits)
}

const INV_ODD: [f64; 11] = [
    1.0,
    1.0 / 3.0,
    1.0 / 5.0,
    1.0 / 7.0,
    1.0 / 9.0,
    1.0 / 11.0,
    1.0 / 13.0,
    1.0 / 15.0,
    1.0 / 17.0,
    1.0 / 19.0,
    1.0 / 21.0,
];

/// ln x for finite x > 0 (normal range), branch-free so slice loops vectorise.
///
/// Method: x = m 2^e with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s), s = (m - 1)/(m + 1),
/// |s| <= 0.1716, by its odd series to s^21 (truncation below 1e-17).
#[inline(always)]
pub fn ln_positive(x: f64) -> f64 {
    let bits = x.to_bits();
    // Exponent and mantissa; shift the mantissa range to [sqrt(1/2), sqrt(2)).
    let e0 = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m0 = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let big = (m0 > std::f64::consts::SQRT_2) as i64;
    let m = m0 * (1.0 - 0.5 * big as f64);
    let e = (e0 + big) as f64;
    let s = (m - 1.0) / (m + 1.0);
    // sum_j s2^j / (2j + 1)
    let p = estrin(&INV_ODD, s * s);
    e * LN2_HI + (2.0 * s * p + e * LN2_LO)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_exp_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = -(i as f64) * 708.0 / 200_000.0 - (i % 7) as f64 * 1e-9;
            let x = x.max(-708.0);
            let (a, b) = (exp_nonpositive(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(f64::NEG_INFINITY) <= 1e-307);
    }

    #[test]
    fn ln_matches_std_ln_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in 1..200_000 {
            let x = 1.0 + i as f64 * 1e-4 + (i % 13) as f64 * 1e-12;
            for y in [x, 1.0 / x, x * 1e7, x * 1e-200] {
                let (a, b) = (ln_positive(y), y.ln());
                worst = worst.max((a - b).abs() / b.abs().max(1.0));
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst error {worst:e}");
        assert_eq!(ln_positive(1.0), 0.0);
    }
}
