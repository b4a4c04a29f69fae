//! Paired statistics for comparing strategies seed by seed; pure, no I/O.
//!
//! This module owns the numbers behind "strategy A beat strategy B": the mean and sample
//! standard deviation of a set of runs, and a two-sided paired Student t-test of the
//! per-seed differences `a[i] - b[i]` with its 95% confidence interval. It also owns the
//! special functions that test needs, implemented here on `f64` with the standard library
//! only:
//!
//! * [`ln_gamma`]: Stirling's series for `x >= 10`, the Taylor series of `ln Gamma` about 2
//!   (after the recurrence `Gamma(x + 1) = x Gamma(x)`) below that, and the reflection
//!   formula for negative arguments;
//! * [`regularized_incomplete_beta`]: the classical continued fraction on whichever side of
//!   the symmetry `I_x(a, b) = 1 - I_{1-x}(b, a)` converges fast; a forward pass of
//!   Lentz's method decides how many terms are needed and the fraction is then summed
//!   backwards, with the terms arranged so large `a` with `x` near 1 does not cancel;
//! * [`student_t_cdf`] and [`student_t_quantile`]: built on the incomplete beta. The tail
//!   probability is always taken from the form `P(|T| > |t|) = I_{nu/(nu+t^2)}(nu/2, 1/2)`,
//!   so a p-value of 1e-200 comes out with full relative precision instead of as
//!   `1 - (1 - 1e-200) = 0`. The quantile is a safeguarded Newton iteration on that tail
//!   probability (on its logarithm in the tails).
//!
//! Accuracy, measured against scipy 1.14.1 and 50-digit mpmath 1.3.0 while this was
//! written, for `nu` in {1, 2, 5, 10, 30, 99, 199, 1000} and `|t| <= 40`: the CDF and
//! p-values are within 7e-14 relative of the exact values (the worst case is the far tail
//! at `nu = 1000`, where `p ~ 1e-200`), and the quantile is within 3e-15 relative of the
//! exact inverse of its `p`. scipy's own `t.ppf` is less accurate than that (about 4e-11
//! relative typically, and 5e-5 at `nu = 1000`, `p ~ 1e-200`). Accuracy holds, somewhat
//! lower, out to `nu ~ 1e12`. No function here panics: non-finite or out-of-domain
//! arguments give NaN.

use std::f64::consts::PI;

/// `ln(sqrt(2 * pi))`.
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// Mean and sample standard deviation (n-1 denominator; std 0 for n < 2).
///
/// An empty slice gives a NaN mean. If any value is NaN or infinite the mean follows IEEE
/// arithmetic (so it is NaN or infinite) and the standard deviation is NaN (for n >= 2).
/// Finite data never overflows internally: the values are rescaled by a power of two first,
/// so a result is infinite only when the true mean or deviation exceeds `f64::MAX`.
#[must_use]
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, 0.0);
    }
    if xs.iter().any(|x| !x.is_finite()) {
        let mean = xs.iter().sum::<f64>() / n as f64;
        return (mean, if n < 2 { 0.0 } else { f64::NAN });
    }
    let (scaled, exp) = normalize(xs);
    let (m, s) = moments(&scaled);
    (scale_pow2(m, exp), scale_pow2(s, exp))
}

/// Result of a two-sided paired t-test of a - b.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PairedTest {
    /// Number of pairs.
    pub n: usize,
    /// Mean of the differences `a[i] - b[i]`.
    pub mean_diff: f64,
    /// Sample standard deviation of the differences (n-1 denominator).
    pub std_diff: f64,
    /// `mean_diff / (std_diff / sqrt(n))`.
    pub t: f64,
    /// Two-sided p-value with `n - 1` degrees of freedom.
    pub p_value: f64,
    /// Lower end of the 95% confidence interval of the mean difference.
    pub ci95_low: f64,
    /// Upper end of the 95% confidence interval of the mean difference.
    pub ci95_high: f64,
}

/// Paired two-sided t-test of the differences `a[i] - b[i]`; None if lengths differ or n < 2.
/// When all differences are identical (std 0): p = 1 if mean diff is 0 else 0,
/// CI = `[mean, mean]`, t = 0 or +-inf.
///
/// The confidence interval is `mean_diff +- q * std_diff / sqrt(n)` with `q` the 0.975
/// quantile of Student t with `n - 1` degrees of freedom. If any input is NaN or infinite,
/// every floating-point field is NaN. For finite inputs no field is NaN: differences that
/// overflow `f64` are handled by working on a power-of-two rescaling of the data (the t
/// statistic and p-value are scale free); only `mean_diff`, `std_diff` and the interval
/// ends can then come out infinite, when their true value is beyond `f64::MAX`.
#[must_use]
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<PairedTest> {
    let n = a.len();
    if b.len() != n || n < 2 {
        return None;
    }
    if a.iter().chain(b).any(|x| !x.is_finite()) {
        return Some(PairedTest {
            n,
            mean_diff: f64::NAN,
            std_diff: f64::NAN,
            t: f64::NAN,
            p_value: f64::NAN,
            ci95_low: f64::NAN,
            ci95_high: f64::NAN,
        });
    }
    // Differences, halved (exactly) if the plain difference overflows somewhere.
    let mut halved = 0;
    let mut d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    if d.iter().any(|x| !x.is_finite()) {
        d = a.iter().zip(b).map(|(x, y)| 0.5 * x - 0.5 * y).collect();
        halved = 1;
    }
    if d.iter().all(|&x| x == d[0]) {
        let m = scale_pow2(d[0], halved);
        let (t, p) = if d[0] == 0.0 {
            (0.0, 1.0)
        } else {
            (f64::INFINITY.copysign(d[0]), 0.0)
        };
        return Some(PairedTest {
            n,
            mean_diff: m,
            std_diff: 0.0,
            t,
            p_value: p,
            ci95_low: m,
            ci95_high: m,
        });
    }
    // Work on the differences rescaled so the largest magnitude is in [1, 2): nothing can
    // overflow or underflow, and power-of-two scaling does not change any rounding.
    let (scaled, exp) = normalize(&d);
    let exp = exp + halved;
    let (m, s) = moments(&scaled);
    let nu = (n - 1) as f64;
    let se = s / (n as f64).sqrt();
    let mut t = m / se;
    if t.is_nan() {
        // Only reachable if rounding made a non-constant sample's deviation exactly zero
        // while its mean is zero too; call it no evidence of a difference.
        t = 0.0;
    }
    let p_value = t_two_sided_tail(t, nu);
    let half = student_t_quantile(0.975, nu) * se;
    Some(PairedTest {
        n,
        mean_diff: scale_pow2(m, exp),
        std_diff: scale_pow2(s, exp),
        t,
        p_value,
        ci95_low: scale_pow2(m - half, exp),
        ci95_high: scale_pow2(m + half, exp),
    })
}

/// Student t CDF with nu degrees of freedom (nu > 0, real).
///
/// Returns NaN if `t` or `nu` is NaN, or `nu` is not a finite positive number; `t = -inf`
/// gives 0 and `t = +inf` gives 1. The lower tail for `t < 0` (and so the upper tail, by
/// symmetry) keeps full relative precision however small it is.
#[must_use]
pub fn student_t_cdf(t: f64, nu: f64) -> f64 {
    if t.is_nan() || !valid_nu(nu) {
        return f64::NAN;
    }
    let tail = 0.5 * t_two_sided_tail(t, nu);
    if t < 0.0 { tail } else { 1.0 - tail }
}

/// Quantile (inverse CDF) of Student t, p in (0,1).
///
/// `p = 0` gives `-inf`, `p = 1` gives `+inf`; `p` outside `[0, 1]`, NaN, or an invalid
/// `nu` (not finite and positive) gives NaN. The result is within a few ulps of the exact
/// inverse of `p`, including far in the tails (about 5e-14 relative at `p = 1e-300`); it is
/// `+-inf` only when the true quantile exceeds `f64::MAX` (e.g. `nu = 1`, `p = 1e-310`).
#[must_use]
pub fn student_t_quantile(p: f64, nu: f64) -> f64 {
    if p.is_nan() || !valid_nu(nu) || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    if p == 0.5 {
        return 0.0;
    }
    // Two-sided tail `alpha = P(|T| > |t|)` and central mass `c = 1 - alpha`, both exact:
    // for p in [0.5, 1], 1 - p and 2p - 1 are exact (Sterbenz), and 2p is always exact.
    let (sign, alpha, central) = if p < 0.5 {
        (-1.0, 2.0 * p, 1.0 - 2.0 * p)
    } else {
        (1.0, 2.0 * (1.0 - p), 2.0 * p - 1.0)
    };
    let t = if alpha > 0.5 {
        quantile_central(central, nu)
    } else {
        quantile_tail(alpha, nu)
    };
    sign * t
}

/// `ln |Gamma(x)|`.
///
/// Within about 5e-16 relative for `x > 0` (checked against mpmath on (0, 12] and at large
/// arguments), including near the roots at 1 and 2. Poles (0, -1, -2, ...) give `+inf`;
/// NaN and `-inf` give NaN; `+inf` gives `+inf`.
#[must_use]
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() || x == f64::NEG_INFINITY {
        return f64::NAN;
    }
    if x == f64::INFINITY {
        return f64::INFINITY;
    }
    if x <= 0.0 {
        if x == x.floor() {
            return f64::INFINITY;
        }
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        return (PI / sin_pi(x).abs()).ln() - ln_gamma(1.0 - x);
    }
    if x >= 10.0 {
        stirling(x)
    } else if x >= 2.5 {
        // Gamma(x) = (x-1)(x-2)...(z) Gamma(z), z in [1.5, 2.5); each x - k is exact.
        let mut z = x;
        let mut prod = 1.0;
        while z >= 2.5 {
            z -= 1.0;
            prod *= z;
        }
        prod.ln() + ln_gamma_2_plus(z - 2.0)
    } else if x >= 1.5 {
        ln_gamma_2_plus(x - 2.0)
    } else if x >= 0.5 {
        // Gamma(1 + e) = Gamma(2 + e) / (1 + e), with e = x - 1 exact.
        let e = x - 1.0;
        ln_gamma_2_plus(e) - e.ln_1p()
    } else {
        // Gamma(x) = Gamma(2 + x) / (x (1 + x)).
        ln_gamma_2_plus(x) - x.ln_1p() - x.ln()
    }
}

/// `ln Gamma(2 + e)` for `|e| <= 1/2` by its Taylor series
/// `(1 - gamma) e + sum_{k >= 2} (-1)^k (zeta(k) - 1) / k * e^k`; terms fall like `(e/2)^k`,
/// so 30 terms reach below 1e-20 at the ends of the interval.
fn ln_gamma_2_plus(e: f64) -> f64 {
    // Coefficients (1 - Euler's gamma), then (-1)^k (zeta(k) - 1) / k for k = 2..=30,
    // evaluated with mpmath 1.3.0 at 40 digits and rounded to f64.
    const C: [f64; 30] = [
        0.42278433509846713,
        0.3224670334241132,
        -0.0673523010531981,
        0.020580808427784546,
        -0.007385551028673986,
        0.0028905103307415234,
        -0.001192753911703261,
        0.0005096695247430425,
        -0.00022315475845357939,
        9.945751278180853e-05,
        -4.492623673813314e-05,
        2.050721277567069e-05,
        -9.439488275268397e-06,
        4.374866789907488e-06,
        -2.039215753801366e-06,
        9.55141213040742e-07,
        -4.492469198764566e-07,
        2.1207184805554665e-07,
        -1.0043224823968099e-07,
        4.7698101693639804e-08,
        -2.2711094608943164e-08,
        1.0838659214896955e-08,
        -5.183475041970047e-09,
        2.4836745438024785e-09,
        -1.1921401405860912e-09,
        5.731367241678862e-10,
        -2.7595228851242334e-10,
        1.330476437424449e-10,
        -6.4229645638381e-11,
        3.1044247747322276e-11,
    ];
    let mut acc = 0.0;
    for c in C.iter().rev() {
        acc = acc * e + c;
    }
    acc * e
}

/// Regularized incomplete beta I_x(a, b).
///
/// Defined for `0 <= x <= 1` and finite `a, b > 0`; anything else (including NaN) gives
/// NaN. The result has near full relative precision on the side of the symmetry line
/// `x = (a + 1) / (a + b + 2)` where it is small; on the other side it is computed as one
/// minus the small complementary value. Large `a` and `b` together lose some relative
/// accuracy (about 3e-13 at `a = 1e4`, `b = 1e3`).
#[must_use]
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !ok(a) || !ok(b) || x.is_nan() || !(0.0..=1.0).contains(&x) {
        return f64::NAN;
    }
    ibeta_arg(a, b, BetaArg::from_pair(x, 1.0 - x))
}

// ---------------------------------------------------------------------------------------
// Moments.

/// Rescales finite values by `2^-e` so the largest magnitude lies in [1, 2); returns the
/// scaled values and `e`. All zeros give `e = 0`.
fn normalize(xs: &[f64]) -> (Vec<f64>, i32) {
    let max = xs.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()));
    if max == 0.0 {
        return (xs.to_vec(), 0);
    }
    let mut e = max.log2().floor() as i32;
    // log2 may be off by one right at a power of two; settle it exactly.
    while scale_pow2(max, -e) >= 2.0 {
        e += 1;
    }
    while scale_pow2(max, -e) < 1.0 {
        e -= 1;
    }
    (xs.iter().map(|&x| scale_pow2(x, -e)).collect(), e)
}

/// `x * 2^e` without overflowing the factor itself (exact unless the result is subnormal
/// or overflows).
fn scale_pow2(x: f64, e: i32) -> f64 {
    let mut x = x;
    let mut e = e;
    while e != 0 {
        let step = e.clamp(-1000, 1000);
        x *= f64::from_bits(((1023 + step) as u64) << 52);
        e -= step;
    }
    x
}

/// Mean and sample standard deviation of finite values of moderate size (no overflow),
/// using a compensated sum for the mean and the corrected two-pass variance.
fn moments(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = compensated_sum(xs.iter().copied()) / n;
    if xs.len() < 2 {
        return (mean, 0.0);
    }
    let dev = compensated_sum(xs.iter().map(|&x| x - mean));
    let sq = compensated_sum(xs.iter().map(|&x| (x - mean) * (x - mean)));
    let var = ((sq - dev * dev / n) / (n - 1.0)).max(0.0);
    (mean, var.sqrt())
}

/// Neumaier's compensated summation.
fn compensated_sum(xs: impl Iterator<Item = f64>) -> f64 {
    let mut sum = 0.0_f64;
    let mut comp = 0.0_f64;
    for x in xs {
        let s = sum + x;
        if sum.abs() >= x.abs() {
            comp += (sum - s) + x;
        } else {
            comp += (x - s) + sum;
        }
        sum = s;
    }
    sum + comp
}

// ---------------------------------------------------------------------------------------
// Gamma and beta functions.

/// Stirling's series remainder `ln Gamma(x) - [(x - 1/2) ln x - x + ln sqrt(2 pi)]`, x >= 10.
fn stirling_delta(x: f64) -> f64 {
    // B_{2k} / (2k (2k - 1)) for k = 1..8; at x = 10 the first omitted term is below 1e-18.
    const C: [f64; 8] = [
        1.0 / 12.0,
        -1.0 / 360.0,
        1.0 / 1260.0,
        -1.0 / 1680.0,
        1.0 / 1188.0,
        -691.0 / 360_360.0,
        1.0 / 156.0,
        -3617.0 / 122_400.0,
    ];
    let w = 1.0 / (x * x);
    let mut acc = 0.0;
    for c in C.iter().rev() {
        acc = acc * w + c;
    }
    acc / x
}

/// `ln Gamma(x)` for x >= 10 by Stirling's series.
fn stirling(x: f64) -> f64 {
    (x - 0.5) * x.ln() - x + LN_SQRT_2PI + stirling_delta(x)
}

/// `ln B(a, b)` for a, b > 0, arranged so large arguments do not cancel catastrophically.
fn ln_beta(a: f64, b: f64) -> f64 {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    let s = a + b;
    if a >= 10.0 {
        // Both large: the Stirling main terms combine into logs of ratios.
        (a - 0.5) * (a / s).ln() + (b - 0.5) * (-a / s).ln_1p() - 0.5 * s.ln()
            + LN_SQRT_2PI
            + (stirling_delta(a) + stirling_delta(b) - stirling_delta(s))
    } else if b >= 10.0 {
        // ln Gamma(b) - ln Gamma(a + b) by Stirling, without forming either.
        let ratio =
            -(b - 0.5) * (a / b).ln_1p() - a * s.ln() + a + (stirling_delta(b) - stirling_delta(s));
        ln_gamma(a) + ratio
    } else {
        ln_gamma(a) + ln_gamma(b) - ln_gamma(s)
    }
}

/// `sin(pi x)` with exact argument reduction.
fn sin_pi(x: f64) -> f64 {
    // r = x mod 2 in (-2, 2), exactly; then fold into [-1/2, 1/2] using sin symmetries.
    let mut r = x % 2.0;
    if r > 1.0 {
        r -= 2.0;
    } else if r < -1.0 {
        r += 2.0;
    }
    // now r in [-1, 1]; sin(pi r) = sin(pi (1 - r)) = -sin(pi (-1 - r))
    if r > 0.5 {
        r = 1.0 - r;
    } else if r < -0.5 {
        r = -1.0 - r;
    }
    (PI * r).sin()
}

// ---------------------------------------------------------------------------------------
// Incomplete beta.

/// An argument of the incomplete beta with its complement and both logarithms, each
/// computed as directly as the caller can, so that none of them loses precision to `1 - x`.
#[derive(Clone, Copy)]
struct BetaArg {
    x: f64,
    y: f64,
    ln_x: f64,
    ln_y: f64,
}

impl BetaArg {
    /// From `x` and `y = 1 - x` (both in [0, 1]).
    fn from_pair(x: f64, y: f64) -> Self {
        let ln_of = |u: f64, v: f64| if u <= 0.5 { u.ln() } else { (-v).ln_1p() };
        BetaArg {
            x,
            y,
            ln_x: ln_of(x, y),
            ln_y: ln_of(y, x),
        }
    }

    fn swapped(self) -> Self {
        BetaArg {
            x: self.y,
            y: self.x,
            ln_x: self.ln_y,
            ln_y: self.ln_x,
        }
    }

    /// True where the continued fraction for `I_x(a, b)` converges fast:
    /// `x < (a + 1) / (a + b + 2)`, tested on whichever of `x`, `y` is the smaller.
    fn direct_side(&self, a: f64, b: f64) -> bool {
        if self.x <= 0.5 {
            self.x < (a + 1.0) / (a + b + 2.0)
        } else {
            self.y > (b + 1.0) / (a + b + 2.0)
        }
    }
}

/// `I_x(a, b)` for valid `a, b > 0` (NaN propagates).
fn ibeta_arg(a: f64, b: f64, arg: BetaArg) -> f64 {
    if arg.ln_x == f64::NEG_INFINITY {
        return 0.0;
    }
    if arg.ln_y == f64::NEG_INFINITY {
        return 1.0;
    }
    if arg.direct_side(a, b) {
        ibeta_direct(a, b, arg)
    } else {
        1.0 - ibeta_direct(b, a, arg.swapped())
    }
}

/// `ln I_x(a, b)` for valid `a, b > 0`, finite even where `I_x` itself underflows.
fn ln_ibeta_arg(a: f64, b: f64, arg: BetaArg) -> f64 {
    if arg.ln_x == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if arg.ln_y == f64::NEG_INFINITY {
        return 0.0;
    }
    if arg.direct_side(a, b) {
        let (hi, lo) = ln_ibeta_direct(a, b, arg);
        hi + lo
    } else {
        (-ibeta_direct(b, a, arg.swapped())).ln_1p()
    }
}

/// `I_x(a, b)` straight from the continued fraction (see [`ln_ibeta_direct`]).
fn ibeta_direct(a: f64, b: f64, arg: BetaArg) -> f64 {
    let (hi, lo) = ln_ibeta_direct(a, b, arg);
    hi.exp() * (1.0 + lo)
}

/// `ln I_x(a, b)` straight from the continued fraction, as an unevaluated sum `hi + lo`;
/// meant for the side where [`BetaArg::direct_side`] holds, where the fraction converges
/// quickly. The logarithm of a tail of 1e-130 is about -300, and rounding that sum to one
/// double alone would cost ~3e-14 relative; carrying the rounding errors of the products
/// and sums in `lo` avoids that.
fn ln_ibeta_direct(a: f64, b: f64, arg: BetaArg) -> (f64, f64) {
    // I_x(a, b) = x^a y^b / (a B(a, b)) / K, with K the continued fraction below.
    let (p1, e1) = two_prod(a, arg.ln_x);
    let (p2, e2) = two_prod(b, arg.ln_y);
    let terms = [
        p2,
        -ln_beta(a, b),
        -a.ln(),
        -beta_continued_fraction(a, b, arg.x, arg.y).ln(),
    ];
    let mut hi = p1;
    let mut lo = e1 + e2;
    for term in terms {
        let (s, e) = two_sum(hi, term);
        hi = s;
        lo += e;
    }
    (hi, lo)
}

/// `a * b` and its rounding error (0 if the product is not finite).
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    if p.is_finite() {
        (p, a.mul_add(b, -p))
    } else {
        (p, 0.0)
    }
}

/// `a + b` and its rounding error (0 if the sum is not finite).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    if !s.is_finite() {
        return (s, 0.0);
    }
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// The continued fraction `K = 1 + d1 / (1 + d2 / (1 + ...))` of the incomplete beta, with
/// `d_{2m+1} = -(a+m)(a+b+m) x / ((a+2m)(a+2m+1))` and
/// `d_{2m} = m (b-m) x / ((a+2m-1)(a+2m))`.
///
/// A forward pass by Lentz's method finds how many terms are needed; the fraction is then
/// evaluated backwards over exactly those terms, which does not accumulate rounding the
/// way the forward product of Lentz factors does.
///
/// For large `a` and `x` close to 1 the odd `d`s are close to -1, and the textbook
/// recurrences (`C = 1 + d / C`, `D = 1 / (1 + d D)`, backwards `T = 1 + d / T`) cancel
/// catastrophically, losing about `log10(a)` digits. So `1 + d_{2m+1}` is formed from
/// `y = 1 - x` in closed form (see [`cf_term`]), and each recurrence carries its quantity
/// minus one alongside it, taking whichever of the two forms is accurate at each step.
fn beta_continued_fraction(a: f64, b: f64, x: f64, y: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let n = cf_terms_needed(a, b, x, y);
    // Backwards: T_{n+1} = 1, T_j = 1 + d_j / T_{j+1}, K = T_1; `u` is T - 1.
    let (mut t, mut u) = (1.0_f64, 0.0_f64);
    for j in (1..=n).rev() {
        let (dj, one_plus_dj) = cf_term(a, b, x, y, j);
        let offset = dj / t;
        if offset.abs() <= 0.5 {
            u = offset;
            t = 1.0 + offset;
        } else {
            // T_j = ((1 + d_j) + (T_{j+1} - 1)) / T_{j+1}.
            t = (one_plus_dj + u) / t;
            if t.abs() < TINY {
                t = TINY;
            }
            u = t - 1.0;
        }
    }
    t
}

/// The term `d_j` of the incomplete-beta continued fraction and `1 + d_j`, the latter free of
/// cancellation when `d_j` is near -1: for odd `j = 2m + 1`,
/// `1 + d_j = [a(2m+1-b) + m(3m+2-b) + (a+m)(a+b+m) y] / ((a+2m)(a+2m+1))`, all of whose terms
/// are non-negative when `b <= 2m + 1`. Products are formed as products of ratios so huge
/// `a` or `b` cannot overflow.
fn cf_term(a: f64, b: f64, x: f64, y: f64, j: usize) -> (f64, f64) {
    let m = (j / 2) as f64;
    if j % 2 == 1 {
        let (p, q) = (a + 2.0 * m, a + 2.0 * m + 1.0);
        let ratio = ((a + m) / p) * ((a + b + m) / q);
        let dj = -ratio * x;
        let one_plus = if b <= 2.0 * m + 1.0 {
            (a / p) * ((2.0 * m + 1.0 - b) / q) + (m / p) * ((3.0 * m + 2.0 - b) / q) + ratio * y
        } else {
            1.0 + dj
        };
        (dj, one_plus)
    } else {
        let dj = (m / (a + 2.0 * m - 1.0)) * ((b - m) / (a + 2.0 * m)) * x;
        (dj, 1.0 + dj)
    }
}

/// Number of terms after which the continued fraction has converged to working precision,
/// found by running Lentz's forward recurrence (with the same care for `1 + d_j`, carrying
/// `C - 1` and `D - 1`) until a consecutive odd/even pair of its factors `C_j D_j` is 1 to
/// within an ulp. Odd and even steps converge at very different rates (for large `a` the
/// even factors can be 1e6 times closer to 1), hence the pair.
fn cf_terms_needed(a: f64, b: f64, x: f64, y: f64) -> usize {
    const TINY: f64 = 1e-300;
    const MAX_TERMS: usize = 1_000_000;
    let (mut c, mut c_m1) = (1.0_f64, 0.0_f64); // C_0 = 1, and C_0 - 1
    let (mut d, mut d_m1) = (0.0_f64, -1.0_f64); // D_0 = 0, and D_0 - 1
    let mut prev_settled = false;
    for j in 1..=MAX_TERMS {
        let (dj, one_plus_dj) = cf_term(a, b, x, y, j);
        if dj == 0.0 {
            // Terminating fraction (b a positive integer): the terms before j are exact.
            return j - 1;
        }
        // C_j = 1 + d_j / C_{j-1}: near 1 its offset d_j / C_{j-1} is the accurate form;
        // far from 1 use ((1 + d_j) + (C_{j-1} - 1)) / C_{j-1}. `c_m1` is kept consistent
        // with `c`, so the recurrence stays the stable first-order one.
        let offset = dj / c;
        if offset.abs() <= 0.5 {
            c_m1 = offset;
            c = 1.0 + offset;
        } else {
            c = (one_plus_dj + c_m1) / c;
            if c.abs() < TINY {
                c = TINY;
            }
            c_m1 = c - 1.0;
        }
        // D_j = 1 / g with g = 1 + d_j D_{j-1} = (1 + d_j) + d_j (D_{j-1} - 1), and
        // D_j - 1 = (1 - g) / g = -d_j D_{j-1} / g, again choosing the accurate form.
        let mut g = one_plus_dj + dj * d_m1;
        if g.abs() < TINY {
            g = TINY;
        }
        let offset = -dj * d / g;
        if offset.abs() <= 0.5 {
            d_m1 = offset;
            d = 1.0 + offset;
        } else {
            d = 1.0 / g;
            d_m1 = d - 1.0;
        }
        let settled = (c * d - 1.0).abs() <= f64::EPSILON;
        if settled && prev_settled {
            return j;
        }
        prev_settled = settled;
    }
    MAX_TERMS
}

// ---------------------------------------------------------------------------------------
// Student t.

fn valid_nu(nu: f64) -> bool {
    nu.is_finite() && nu > 0.0
}

/// The incomplete-beta argument `x = nu / (nu + t^2)` of Student t, with `y = t^2 / (nu + t^2)`
/// and both logarithms. `t^2` is carried exactly (as a sum of two doubles, via `mul_add`)
/// into the logarithms, since the tail probability is about `x^(nu/2)` and any relative
/// error in `x` is multiplied by `nu/2`. Huge `|t|` (where `t^2` overflows) is handled in
/// log space, so tails that stay representable do not underflow early.
fn t_beta_arg(t: f64, nu: f64) -> BetaArg {
    let tt = t * t;
    if !tt.is_finite() {
        let ln_s = nu.ln() - 2.0 * t.abs().ln(); // ln(nu / t^2)
        let s = ln_s.exp();
        let l1p = s.ln_1p();
        return BetaArg {
            x: s / (1.0 + s),
            y: 1.0 / (1.0 + s),
            ln_x: ln_s - l1p,
            ln_y: -l1p,
        };
    }
    if tt == 0.0 {
        return BetaArg {
            x: 1.0,
            y: 0.0,
            ln_x: 0.0,
            ln_y: f64::NEG_INFINITY,
        };
    }
    let tt_lo = t.mul_add(t, -tt); // t^2 = tt + tt_lo exactly
    if tt <= nu {
        // r = t^2 / nu = r + r_lo to about twice working precision.
        let r = tt / nu;
        let r_lo = ((-r).mul_add(nu, tt) + tt_lo) / nu;
        let l1p = r.ln_1p() + r_lo / (1.0 + r);
        let ln_r = if r >= f64::MIN_POSITIVE {
            r.ln() + r_lo / r
        } else {
            2.0 * t.abs().ln() - nu.ln() // r is subnormal or underflowed
        };
        BetaArg {
            x: 1.0 / (1.0 + r),
            y: r / (1.0 + r),
            ln_x: -l1p,
            ln_y: ln_r - l1p,
        }
    } else {
        // s = nu / t^2 = s + s_lo.
        let s = nu / tt;
        let s_lo = ((-s).mul_add(tt, nu) - s * tt_lo) / tt;
        let l1p = s.ln_1p() + s_lo / (1.0 + s);
        let ln_s = if s >= f64::MIN_POSITIVE {
            s.ln() + s_lo / s
        } else {
            nu.ln() - 2.0 * t.abs().ln() // s is subnormal or underflowed
        };
        BetaArg {
            x: s / (1.0 + s),
            y: 1.0 / (1.0 + s),
            ln_x: ln_s - l1p,
            ln_y: -l1p,
        }
    }
}

/// Two-sided tail `P(|T| > |t|) = I_{nu/(nu+t^2)}(nu/2, 1/2)`.
fn t_two_sided_tail(t: f64, nu: f64) -> f64 {
    ibeta_arg(0.5 * nu, 0.5, t_beta_arg(t, nu))
}

/// `ln P(|T| > |t|)`, finite even where the tail itself underflows.
fn ln_t_two_sided_tail(t: f64, nu: f64) -> f64 {
    ln_ibeta_arg(0.5 * nu, 0.5, t_beta_arg(t, nu))
}

/// Central mass `P(|T| < |t|) = I_{t^2/(nu+t^2)}(1/2, nu/2)`.
fn t_central(t: f64, nu: f64) -> f64 {
    ibeta_arg(0.5, 0.5 * nu, t_beta_arg(t, nu).swapped())
}

/// `ln` of the Student t density.
fn ln_t_pdf(t: f64, nu: f64) -> f64 {
    let tt = t * t;
    let ln_kernel = if tt.is_finite() {
        (tt / nu).ln_1p()
    } else {
        let r = t.abs() / nu.sqrt();
        if r > 1e150 {
            2.0 * r.ln()
        } else {
            (r * r).ln_1p()
        }
    };
    -0.5 * (nu + 1.0) * ln_kernel - ln_beta(0.5 * nu, 0.5) - 0.5 * nu.ln()
}

/// `t >= 0` with `P(|T| < t) = central`, for `central` in (0, 1/2]. Newton from 0: the
/// central mass is concave in `t`, so the iterates rise monotonically to the root.
fn quantile_central(central: f64, nu: f64) -> f64 {
    let mut t = 0.0_f64;
    for _ in 0..200 {
        let step = (central - t_central(t, nu)) / (2.0 * ln_t_pdf(t, nu).exp());
        t += step;
        if step.is_nan() || step.abs() <= 1e-14 * t.abs() {
            break;
        }
    }
    t
}

/// `t > 0` with `P(|T| > t) = alpha`, for `alpha` in (0, 1/2]; `+inf` if that `t` exceeds
/// `f64::MAX`. Newton on `ln P(|T| > t)` as a function of `ln t` (nearly linear in the
/// tails), applied multiplicatively to `t` so `t` keeps full precision, safeguarded by a
/// bracket and geometric bisection.
fn quantile_tail(alpha: f64, nu: f64) -> f64 {
    let target = alpha.ln();
    if ln_t_two_sided_tail(f64::MAX, nu) > target {
        return f64::INFINITY;
    }
    // For alpha <= 1/2 the root is at least the normal 0.75 quantile (~0.674), since t
    // tails are heavier than normal ones; so [0.5, MAX] brackets it.
    let mut lo = 0.5_f64; // tail(lo) > alpha
    let mut hi = f64::MAX; // tail(hi) <= alpha
    // Start from the smaller of the power-law asymptote of the tail (the tail is below its
    // asymptote, so that solution lies right of the root) and the normal-like guess
    // sqrt(-2 ln alpha); Newton corrects either.
    let ln_t_asym =
        (std::f64::consts::LN_2 + (0.5 * nu - 1.0) * nu.ln() - ln_beta(0.5 * nu, 0.5) - target)
            / nu;
    let mut t = ln_t_asym.exp().min((-2.0 * target).sqrt());
    if !(t > lo && t < hi) {
        t = 1.0;
    }
    for _ in 0..300 {
        let ln_tail = ln_t_two_sided_tail(t, nu);
        let resid = ln_tail - target;
        if resid == 0.0 {
            break;
        }
        if resid > 0.0 {
            lo = lo.max(t);
        } else {
            hi = hi.min(t);
        }
        // d ln(tail) / d ln(t) = -2 t f(t) / tail.
        let slope = -(std::f64::consts::LN_2 + t.ln() + ln_t_pdf(t, nu) - ln_tail).exp();
        let step = -resid / slope; // Newton step in ln t
        if step.abs() <= 1e-14 {
            // Converged: the step is at the noise level of the tail (it may even round
            // to nothing), so take it without consulting the bracket.
            t *= step.exp();
            break;
        }
        let mut next = t * step.exp();
        if !(next > lo && next < hi) {
            next = lo.sqrt() * hi.sqrt();
        }
        let rel = (next - t).abs() / t;
        t = next;
        if rel.is_nan() || rel <= 1e-15 {
            break;
        }
    }
    t
}

// ---------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts `|got - want| <= rel * |want| + abs`.
    fn close(got: f64, want: f64, rel: f64, abs: f64, what: &str) {
        let err = (got - want).abs();
        assert!(
            err <= rel * want.abs() + abs,
            "{what}: got {got:e}, want {want:e}, error {err:e} (rel tol {rel:e}, abs tol {abs:e})"
        );
    }

    // Known answers from scipy 1.14.1 (numpy 2.1.3): scipy.stats.t.cdf(t, nu), as (t, nu, cdf).
    // Each was also confirmed against 50-digit mpmath 1.3.0 to 2e-13 relative.
    const T_CDF: [(f64, f64, f64); 56] = [
        (-40.0, 1.0, 0.007956089912025812),
        (-7.5, 1.0, 0.042192463158841356),
        (-2.0, 1.0, 0.1475836176504332),
        (-0.3, 1.0, 0.4072264209222577),
        (0.5, 1.0, 0.6475836176504333),
        (3.0, 1.0, 0.8975836176504333),
        (15.0, 1.0, 0.9788106953650536),
        (-40.0, 2.0, 0.0003122073360923703),
        (-7.5, 2.0, 0.008658663439686222),
        (-2.0, 2.0, 0.09175170953613696),
        (-0.3, 2.0, 0.3962428304200888),
        (0.5, 2.0, 0.6666666666666667),
        (3.0, 2.0, 0.9522670168666455),
        (15.0, 2.0, 0.997792483699979),
        (-40.0, 5.0, 9.205981085886476e-08),
        (-7.5, 5.0, 0.00033312662448309),
        (-2.0, 5.0, 0.05096973941492914),
        (-0.3, 5.0, 0.38812452113163726),
        (0.5, 5.0, 0.6808505641795355),
        (3.0, 5.0, 0.9849503760512688),
        (15.0, 5.0, 0.9999880778063395),
        (-40.0, 10.0, 1.1404288715428737e-12),
        (-7.5, 10.0, 1.031398548059091e-05),
        (-2.0, 10.0, 0.036694017385370196),
        (-0.3, 10.0, 0.38516030378289934),
        (0.5, 10.0, 0.6860531971285135),
        (3.0, 10.0, 0.9933281724887152),
        (15.0, 10.0, 0.9999999825185428),
        (-40.0, 30.0, 6.863022597203181e-28),
        (-7.5, 30.0, 1.1614624502755246e-08),
        (-2.0, 30.0, 0.02731252248149155),
        (-0.3, 30.0, 0.3831230526421764),
        (0.5, 30.0, 0.6896384975574363),
        (3.0, 30.0, 0.997305017967174),
        (15.0, 30.0, 0.9999999999999991),
        (-40.0, 99.0, 3.1925425801436066e-63),
        (-7.5, 99.0, 1.3901386613965445e-11),
        (-2.0, 99.0, 0.024119846686316487),
        (-0.3, 99.0, 0.3824030808701287),
        (0.5, 99.0, 0.690907677987797),
        (3.0, 99.0, 0.9982922460392106),
        (15.0, 99.0, 1.0),
        (-40.0, 199.0, 2.1697292834645765e-97),
        (-7.5, 199.0, 1.0346932337439376e-12),
        (-2.0, 199.0, 0.023430000200641895),
        (-0.3, 199.0, 0.38224514741224935),
        (0.5, 199.0, 0.6911862438323337),
        (3.0, 199.0, 0.9984775866374469),
        (15.0, 199.0, 1.0),
        (-40.0, 1000.0, 5.239426077586736e-210),
        (-7.5, 1000.0, 7.028646730605745e-14),
        (-2.0, 1000.0, 0.022885173246625833),
        (-0.3, 1000.0, 0.3821197520836221),
        (0.5, 1000.0, 0.6914074595830626),
        (3.0, 1000.0, 0.9986166454778809),
        (15.0, 1000.0, 1.0),
    ];

    // scipy 1.14.1 scipy.stats.t.cdf(t, nu) for large nu, as (t, nu, cdf).
    const T_CDF_BIG_NU: [(f64, f64, f64); 6] = [
        (-8.0, 100000.0, 6.286959938128174e-16),
        (-2.0, 100000.0, 0.022751481728753218),
        (3.0, 100000.0, 0.9986497695579676),
        (-8.0, 100000000.0, 6.221026254114729e-16),
        (-2.0, 100000000.0, 0.022750133297953362),
        (3.0, 100000000.0, 0.9986501016359812),
    ];

    // scipy 1.14.1 scipy.stats.t.ppf(p, nu), as (p, nu, quantile). scipy's ppf (cdflib's
    // stdtrit) is itself only good to about 4e-11 relative here (checked with mpmath), so
    // these are compared at 1e-10.
    const T_PPF: [(f64, f64, f64); 48] = [
        (0.975, 1.0, 12.706204736432095),
        (0.995, 1.0, 63.65674116287399),
        (0.9, 1.0, 3.0776835372078066),
        (0.6, 1.0, 0.32491969623407446),
        (0.001, 1.0, -318.3088389855422),
        (1e-06, 1.0, -318309.88618278794),
        (0.975, 2.0, 4.302652729696142),
        (0.995, 2.0, 9.92484320091807),
        (0.9, 2.0, 1.8856180831641507),
        (0.6, 2.0, 0.28867513459481275),
        (0.001, 2.0, -22.32712476997543),
        (1e-06, 2.0, -707.1057205259351),
        (0.975, 5.0, 2.570581835636314),
        (0.995, 5.0, 4.032142983557536),
        (0.9, 5.0, 1.4758840488558216),
        (0.6, 5.0, 0.2671808657039658),
        (0.001, 5.0, -5.89342953135601),
        (1e-06, 5.0, -24.771029720535676),
        (0.975, 10.0, 2.2281388519649385),
        (0.995, 10.0, 3.16927267261695),
        (0.9, 10.0, 1.3721836411102863),
        (0.6, 10.0, 0.26018482949208005),
        (0.001, 10.0, -4.143700494046624),
        (1e-06, 10.0, -9.75199549094326),
        (0.975, 30.0, 2.0422724563012373),
        (0.995, 30.0, 2.7499956535670305),
        (0.9, 30.0, 1.310415025391396),
        (0.6, 30.0, 0.2556053649519127),
        (0.001, 30.0, -3.3851848668182165),
        (1e-06, 30.0, -5.871117120418899),
        (0.975, 99.0, 1.9842169515086827),
        (0.995, 99.0, 2.6264054572808275),
        (0.9, 99.0, 1.2901614420275025),
        (0.6, 99.0, 0.2540290121505094),
        (0.001, 99.0, -3.174603849755752),
        (1e-06, 99.0, -5.051973998250428),
        (0.975, 199.0, 1.971956544249395),
        (0.995, 199.0, 2.600760216031323),
        (0.9, 199.0, 1.285820209259198),
        (0.6, 199.0, 0.2536860753817326),
        (0.001, 199.0, -3.1316896207313727),
        (1e-06, 199.0, -4.898044059397845),
        (0.975, 1000.0, 1.9623390808264074),
        (0.995, 1000.0, 2.580754698065942),
        (0.9, 1000.0, 1.2823987214609247),
        (0.6, 1000.0, 0.25341451583949864),
        (0.001, 1000.0, -3.098402163912876),
        (1e-06, 1000.0, -4.781608620455028),
    ];

    // Deep-tail quantiles where scipy 1.14.1's t.ppf is visibly wrong (its value is in the
    // comment): here `p` is the double nearest scipy.stats.t.cdf(t, nu) (which agrees with
    // mpmath), and the quantile is the exact inverse of that `p`, from 50-digit mpmath 1.3.0.
    const T_PPF_DEEP: [(f64, f64, f64); 5] = [
        (5.2394260775866807e-210, 1000.0, -40.0), // scipy.stats.t.ppf gives -39.99803008561566
        (3.673141801874347e-176, 1000.0, -35.0),  // scipy.stats.t.ppf gives -34.99926745300822
        (2.169729283464582e-97, 199.0, -40.0),    // scipy.stats.t.ppf gives -39.99999999998506
        (6.863022597203201e-28, 30.0, -40.0),     // scipy.stats.t.ppf gives -40.00000000000163
        (0.007956089912025814, 1.0, -40.0),       // scipy.stats.t.ppf gives -39.999999999998316
    ];

    // scipy 1.14.1 scipy.special.gammaln(x), as (x, ln|Gamma(x)|).
    const LN_GAMMA: [(f64, f64); 11] = [
        (1e-05, 11.512919692895826),
        (0.5, 0.5723649429247),
        (1.5, -0.12078223763524526),
        (2.5, 0.2846828704729192),
        (3.7, 1.428072326665388),
        (10.0, 12.801827480081469),
        (25.5, 56.38916764371994),
        (100.25, 360.28455963776423),
        (100000.0, 1051287.7089736569),
        (-2.5, -0.05624371649767401),
        (-0.3, 1.4648400508576027),
    ];

    // scipy 1.14.1 scipy.special.betainc(a, b, x), as (x, a, b, I_x(a, b)).
    const INC_BETA: [(f64, f64, f64, f64); 10] = [
        (0.3, 2.0, 3.0, 0.34829999999999994),
        (0.5, 0.5, 0.5, 0.5000000000000001),
        (0.1, 0.25, 0.5, 0.43341042620175696),
        (0.9, 10.0, 1.5, 0.5401970065018546),
        (0.2, 50.0, 50.0, 1.3286199631860443e-11),
        (0.55, 40.0, 30.0, 0.35525199144143205),
        (0.999, 3.0, 0.05, 0.23814589541589412),
        (0.001, 0.5, 1000.0, 0.842752725733276),
        (0.7, 1.0, 1.0, 0.7),
        (0.25, 500.0, 0.5, 2.7174454574157437e-303),
    ];

    const NUS: [f64; 8] = [1.0, 2.0, 5.0, 10.0, 30.0, 99.0, 199.0, 1000.0];

    #[test]
    fn cdf_matches_scipy() {
        for &(t, nu, want) in T_CDF.iter().chain(T_CDF_BIG_NU.iter()) {
            close(
                student_t_cdf(t, nu),
                want,
                1e-12,
                0.0,
                &format!("cdf({t}, {nu})"),
            );
        }
    }

    #[test]
    fn cdf_closed_forms() {
        // nu = 1 is Cauchy: F(t) = 1/2 + atan(t)/pi; nu = 2: F(t) = (1 + t / sqrt(2 + t^2)) / 2.
        for &t in &[-40.0, -3.0, -0.7, 0.0, 0.2, 1.0, 6.0] {
            let f = student_t_cdf(t, 1.0);
            close(f, 0.5 + f64::atan(t) / PI, 2e-15, 2e-16, "Cauchy cdf");
            close(
                student_t_cdf(t, 2.0),
                0.5 * (1.0 + t / (2.0 + t * t).sqrt()),
                2e-15,
                2e-16,
                "nu=2 cdf",
            );
        }
        // Far Cauchy tail: F(-t) = atan(1/t)/pi, about 1/(pi t), with full relative precision.
        close(
            student_t_cdf(-1e10, 1.0),
            f64::atan(1e-10) / PI,
            1e-14,
            0.0,
            "Cauchy far tail",
        );
    }

    #[test]
    fn cdf_symmetry() {
        for &nu in NUS.iter().chain(&[0.3, 2.5, 1e6]) {
            for i in 0..=160 {
                let t = -40.0 + 0.5 * f64::from(i);
                let lower = student_t_cdf(-t, nu);
                let upper = student_t_cdf(t, nu);
                // 1 - upper is exact up to upper's own rounding (~1.1e-16 absolute).
                close(
                    lower,
                    1.0 - upper,
                    0.0,
                    3e-16,
                    &format!("symmetry t={t} nu={nu}"),
                );
                assert!((0.0..=1.0).contains(&lower), "cdf out of [0,1]");
            }
            assert_eq!(student_t_cdf(0.0, nu), 0.5);
        }
    }

    #[test]
    fn cdf_is_monotone() {
        for &nu in &NUS {
            let mut prev = 0.0;
            for i in 0..=800 {
                let t = -40.0 + 0.1 * f64::from(i);
                let f = student_t_cdf(t, nu);
                assert!(f >= prev, "cdf not monotone at t={t} nu={nu}: {f} < {prev}");
                prev = f;
            }
        }
    }

    #[test]
    fn quantile_matches_scipy() {
        for &(p, nu, want) in &T_PPF {
            close(
                student_t_quantile(p, nu),
                want,
                1e-10,
                0.0,
                &format!("q({p}, {nu})"),
            );
        }
    }

    #[test]
    fn quantile_deep_tail_matches_mpmath() {
        for &(p, nu, want) in &T_PPF_DEEP {
            close(
                student_t_quantile(p, nu),
                want,
                1e-13,
                0.0,
                &format!("q({p:e}, {nu})"),
            );
        }
    }

    #[test]
    fn quantile_closed_forms() {
        // nu = 1: q(p) = tan(pi (p - 1/2)) = -1 / tan(pi p);
        // nu = 2: q(p) = (2p - 1) / sqrt(2 p (1 - p)).
        for &p in &[1e-12, 0.001, 0.025, 0.2, 0.4, 0.5, 0.6, 0.975, 0.999] {
            let cauchy = if p < 0.5 {
                -1.0 / (PI * p).tan()
            } else {
                1.0 / (PI * (1.0 - p)).tan()
            };
            close(student_t_quantile(p, 1.0), cauchy, 1e-14, 1e-16, "Cauchy q");
            close(
                student_t_quantile(p, 2.0),
                (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt(),
                1e-14,
                0.0,
                "nu=2 q",
            );
        }
    }

    #[test]
    fn quantile_inverts_cdf() {
        // p -> t -> p over 300 orders of magnitude of the lower tail, and the upper tail.
        for &nu in NUS.iter().chain(&[0.5, 3.5, 1e5]) {
            for k in 0..=60 {
                let p = 0.37 * 10f64.powi(-5 * k);
                let t = student_t_quantile(p, nu);
                if !t.is_finite() {
                    // Only legitimate when the true quantile overflows (tiny nu, tiny p).
                    assert!(nu < 1.0 && t == f64::NEG_INFINITY, "q({p:e}, {nu}) = {t}");
                    continue;
                }
                close(
                    student_t_cdf(t, nu),
                    p,
                    1e-12,
                    0.0,
                    &format!("cdf(q({p:e}, {nu}))"),
                );
            }
            for i in 1..100 {
                let p = f64::from(i) / 100.0;
                let t = student_t_quantile(p, nu);
                close(
                    student_t_cdf(t, nu),
                    p,
                    1e-14,
                    0.0,
                    &format!("cdf(q({p}, {nu}))"),
                );
                // Exact antisymmetry of the quantile around 1/2 where 1 - p is exact.
                if p >= 0.5 {
                    assert_eq!(student_t_quantile(1.0 - p, nu), -t);
                }
            }
        }
    }

    #[test]
    fn cdf_then_quantile_recovers_t() {
        for &nu in &NUS {
            for i in 0..80 {
                let t = -40.0 + 0.5 * f64::from(i) + 0.123;
                let back = student_t_quantile(student_t_cdf(t, nu), nu);
                close(back, t, 1e-12, 0.0, &format!("q(cdf({t}, {nu}))"));
            }
        }
    }

    #[test]
    fn ln_gamma_matches_scipy() {
        for &(x, want) in &LN_GAMMA {
            close(ln_gamma(x), want, 1e-14, 1e-16, &format!("ln_gamma({x})"));
        }
        assert_eq!(ln_gamma(1.0), 0.0);
        assert_eq!(ln_gamma(2.0), 0.0);
        // Factorials: ln(19!) exactly representable inputs.
        let ln_fact_19: f64 = (1..=19).map(|k| f64::from(k).ln()).sum();
        close(ln_gamma(20.0), ln_fact_19, 1e-15, 0.0, "ln_gamma(20)");
        assert!(ln_gamma(0.0).is_infinite() && ln_gamma(-3.0).is_infinite());
        assert!(ln_gamma(f64::NAN).is_nan());
    }

    #[test]
    fn incomplete_beta_matches_scipy() {
        for &(x, a, b, want) in &INC_BETA {
            close(
                regularized_incomplete_beta(x, a, b),
                want,
                1e-12,
                0.0,
                &format!("I_{x}({a}, {b})"),
            );
        }
    }

    #[test]
    fn incomplete_beta_identities() {
        for &(a, b) in &[
            (0.5, 0.5),
            (2.0, 3.0),
            (7.5, 0.5),
            (0.5, 40.0),
            (30.0, 20.0),
        ] {
            assert_eq!(regularized_incomplete_beta(0.0, a, b), 0.0);
            assert_eq!(regularized_incomplete_beta(1.0, a, b), 1.0);
            for i in 1..20 {
                let x = f64::from(i) / 20.0;
                let lhs = regularized_incomplete_beta(x, a, b);
                let rhs = 1.0 - regularized_incomplete_beta(1.0 - x, b, a);
                close(lhs, rhs, 1e-13, 1e-15, &format!("symmetry I_{x}({a},{b})"));
            }
        }
        // I_x(a, 1) = x^a and I_x(1, b) = 1 - (1 - x)^b.
        close(
            regularized_incomplete_beta(0.3, 4.5, 1.0),
            0.3f64.powf(4.5),
            1e-14,
            0.0,
            "x^a",
        );
        close(
            regularized_incomplete_beta(0.3, 1.0, 2.5),
            1.0 - 0.7f64.powf(2.5),
            1e-14,
            0.0,
            "1-(1-x)^b",
        );
        for bad in [
            (-0.1, 1.0, 1.0),
            (1.1, 1.0, 1.0),
            (0.5, 0.0, 1.0),
            (0.5, 1.0, f64::NAN),
        ] {
            assert!(regularized_incomplete_beta(bad.0, bad.1, bad.2).is_nan());
        }
    }

    #[test]
    fn mean_std_basics() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        close(m, 2.5, 0.0, 0.0, "mean");
        close(s, (5.0f64 / 3.0).sqrt(), 1e-15, 0.0, "std");
        assert_eq!(mean_std(&[7.25]), (7.25, 0.0));
        let (m, s) = mean_std(&[]);
        assert!(m.is_nan() && s == 0.0);
        // No overflow for data near f64::MAX: mean 1e308/3, std sqrt(4/3) * 1e308.
        let (m, s) = mean_std(&[1e308, 1e308, -1e308]);
        close(m, 1e308 / 3.0, 1e-15, 0.0, "huge mean");
        close(s, (4.0f64 / 3.0).sqrt() * 1e308, 1e-15, 0.0, "huge std");
        // Subnormal data keep their precision.
        let tiny = f64::from_bits(3); // 3 * 2^-1074
        let (m, s) = mean_std(&[tiny, tiny, tiny]);
        assert_eq!((m, s), (tiny, 0.0));
        let (m, s) = mean_std(&[1.0, f64::NAN]);
        assert!(m.is_nan() && s.is_nan());
    }

    #[test]
    fn paired_test_matches_scipy_ttest_rel() {
        // scipy 1.14.1: r = scipy.stats.ttest_rel(a, b); r.statistic, r.pvalue,
        // r.confidence_interval(0.95); mean and std(ddof=1) of a - b from numpy 2.1.3.
        let a = [0.82, 0.61, 0.93, 0.77, 0.88, 0.70, 0.95, 0.66];
        let b = [0.75, 0.64, 0.81, 0.70, 0.86, 0.61, 0.90, 0.69];
        let r = paired_t_test(&a, &b).expect("valid input");
        assert_eq!(r.n, 8);
        close(r.mean_diff, 0.045, 1e-14, 0.0, "mean_diff");
        close(r.std_diff, 0.05451081150953973, 1e-13, 0.0, "std_diff");
        close(r.t, 2.3349353474824692, 1e-13, 0.0, "t");
        close(r.p_value, 0.05223296318320154, 1e-12, 0.0, "p");
        close(r.ci95_low, -0.0005721788769888908, 0.0, 1e-14, "ci low");
        close(r.ci95_high, 0.09057217887698889, 0.0, 1e-14, "ci high");
        // Swapping the arms negates everything but the p-value.
        let s = paired_t_test(&b, &a).unwrap();
        assert_eq!((s.t, s.p_value), (-r.t, r.p_value));
        close(s.ci95_low, -r.ci95_high, 0.0, 1e-17, "swapped ci");
    }

    #[test]
    fn paired_test_p_value_has_no_cancellation() {
        // A huge, consistent effect: t ~ 1e3 with 29 degrees of freedom gives p ~ 1e-70,
        // which must come out positive and equal to the two tails of the t distribution.
        let a: Vec<f64> = (0..30).map(|i| 10.0 + 0.001 * f64::from(i % 7)).collect();
        let b: Vec<f64> = (0..30).map(|i| 9.0 + 0.001 * f64::from(i % 5)).collect();
        let r = paired_t_test(&a, &b).unwrap();
        assert!(r.t > 100.0 && r.p_value > 0.0 && r.p_value < 1e-40, "{r:?}");
        close(
            r.p_value,
            2.0 * student_t_cdf(-r.t, 29.0),
            1e-15,
            0.0,
            "p = 2 F(-|t|)",
        );
        let q = student_t_quantile(0.975, 29.0);
        let half = q * r.std_diff / 30f64.sqrt();
        close(r.ci95_low, r.mean_diff - half, 1e-15, 0.0, "ci low");
        close(r.ci95_high, r.mean_diff + half, 1e-15, 0.0, "ci high");
    }

    #[test]
    fn paired_test_degenerate_inputs() {
        assert_eq!(paired_t_test(&[1.0, 2.0], &[1.0]), None);
        assert_eq!(paired_t_test(&[1.0], &[0.0]), None);
        assert_eq!(paired_t_test(&[], &[]), None);

        // All differences equal.
        let r = paired_t_test(&[1.5, 2.5, 3.5], &[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            (r.mean_diff, r.std_diff, r.t, r.p_value),
            (0.5, 0.0, f64::INFINITY, 0.0)
        );
        assert_eq!((r.ci95_low, r.ci95_high), (0.5, 0.5));
        let r = paired_t_test(&[1.0, 2.0, 3.0], &[1.5, 2.5, 3.5]).unwrap();
        assert_eq!((r.t, r.p_value), (f64::NEG_INFINITY, 0.0));
        let r = paired_t_test(&[4.0, 5.0], &[4.0, 5.0]).unwrap();
        assert_eq!(
            (r.mean_diff, r.std_diff, r.t, r.p_value),
            (0.0, 0.0, 0.0, 1.0)
        );
        assert_eq!((r.ci95_low, r.ci95_high), (0.0, 0.0));

        // Non-finite inputs give NaN fields, not a panic.
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let r = paired_t_test(&[1.0, bad, 3.0], &[0.0, 1.0, 2.0]).unwrap();
            assert_eq!(r.n, 3);
            for v in [
                r.mean_diff,
                r.std_diff,
                r.t,
                r.p_value,
                r.ci95_low,
                r.ci95_high,
            ] {
                assert!(v.is_nan());
            }
        }
    }

    #[test]
    fn paired_test_never_nan_for_finite_inputs() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(7),
            1e-300,
            1e300,
            0.1,
        ];
        for (i, &x) in specials.iter().enumerate() {
            for (j, &y) in specials.iter().enumerate() {
                let a = [x, y, specials[(i + j) % specials.len()], 0.25];
                let b = [y, -x, 0.5, specials[(i * j + 3) % specials.len()]];
                let r = paired_t_test(&a, &b).unwrap();
                let fields = [
                    r.mean_diff,
                    r.std_diff,
                    r.t,
                    r.p_value,
                    r.ci95_low,
                    r.ci95_high,
                ];
                assert!(
                    fields.iter().all(|v| !v.is_nan()),
                    "NaN for a={a:?} b={b:?}: {r:?}"
                );
                assert!((0.0..=1.0).contains(&r.p_value));
                assert!(
                    r.ci95_low <= r.mean_diff && r.mean_diff <= r.ci95_high,
                    "{r:?}"
                );
            }
        }
    }

    #[test]
    fn paired_test_is_scale_free() {
        // Scaling both arms by a power of two changes nothing but the units: the t statistic
        // and p-value are identical, including when the differences would overflow.
        let a = [0.82, 0.61, 0.93, 0.77, 0.88];
        let b = [0.75, 0.64, 0.81, 0.70, 0.86];
        let base = paired_t_test(&a, &b).unwrap();
        for e in [-1000, -600, -3, 5, 600, 1023] {
            let k = scale_pow2(1.0, e);
            let sa: Vec<f64> = a.iter().map(|x| x * k).collect();
            let sb: Vec<f64> = b.iter().map(|x| x * k).collect();
            let r = paired_t_test(&sa, &sb).unwrap();
            close(r.t, base.t, 1e-15, 0.0, &format!("t at scale 2^{e}"));
            close(
                r.p_value,
                base.p_value,
                1e-14,
                0.0,
                &format!("p at scale 2^{e}"),
            );
        }
        // Opposite huge values: a - b overflows, the test still works on halved data.
        let a = [f64::MAX, 0.9 * f64::MAX, 0.7 * f64::MAX];
        let b = [-f64::MAX, -0.8 * f64::MAX, -0.9 * f64::MAX];
        let r = paired_t_test(&a, &b).unwrap();
        assert!(
            r.t.is_finite() && r.t > 0.0 && r.p_value > 0.0 && r.p_value < 1.0,
            "{r:?}"
        );
        assert_eq!(r.mean_diff, f64::INFINITY); // the true mean difference is ~1.7 * MAX
    }

    #[test]
    fn special_arguments() {
        assert_eq!(student_t_cdf(f64::NEG_INFINITY, 3.0), 0.0);
        assert_eq!(student_t_cdf(f64::INFINITY, 3.0), 1.0);
        assert!(student_t_cdf(f64::NAN, 3.0).is_nan());
        assert!(student_t_cdf(1.0, 0.0).is_nan());
        assert!(student_t_cdf(1.0, -2.0).is_nan());
        assert!(student_t_cdf(1.0, f64::INFINITY).is_nan());
        assert_eq!(student_t_quantile(0.0, 3.0), f64::NEG_INFINITY);
        assert_eq!(student_t_quantile(1.0, 3.0), f64::INFINITY);
        assert_eq!(student_t_quantile(0.5, 3.0), 0.0);
        for bad in [-0.1, 1.5, f64::NAN] {
            assert!(student_t_quantile(bad, 3.0).is_nan());
        }
        assert!(student_t_quantile(0.3, f64::NAN).is_nan());
        // Huge finite |t|: tails stay finite and correct instead of NaN: for nu = 1,
        // F(-t) ~ 1/(pi t).
        close(
            student_t_cdf(-1e200, 1.0),
            1.0 / (PI * 1e200),
            1e-12,
            0.0,
            "nu=1, t=-1e200",
        );
        assert_eq!(student_t_cdf(-f64::MAX, 1000.0), 0.0);
        // The Cauchy quantile overflows only when it truly exceeds f64::MAX.
        close(
            student_t_quantile(1e-300, 1.0),
            -1.0 / (PI * 1e-300),
            1e-12,
            0.0,
            "Cauchy 1e-300",
        );
        assert_eq!(student_t_quantile(1e-310, 1.0), f64::NEG_INFINITY);
    }
}
