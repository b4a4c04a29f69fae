//! Paired statistics for comparing strategies seed by seed; pure, no I/O.
//!
//! This module owns the numbers behind "strategy A beat strategy B": the mean and sample
//! standard deviation of a set of runs ([`mean_std`]), a two-sided paired Student t-test of
//! the per-seed differences `a[i] - b[i]` with the 95% confidence interval of their mean
//! ([`paired_t_test`]), and how a p-value is printed ([`format_p`]). The Student t
//! distribution comes from the `statrs` crate; nothing here implements a special function.
//!
//! * Two-sided p-value: `P(|T| > |t|)`. On the tail side it is `2 F(-|t|)` from
//!   `statrs::distribution::StudentsT::cdf`, which evaluates the tail itself (no `1 - x`
//!   cancellation), so small p-values keep ~1e-12 relative precision. Near `p = 1` (|t|
//!   tiny) it is `1 - I_{t^2/(nu+t^2)}(1/2, nu/2)` with statrs' `beta_reg`, because
//!   `StudentsT::cdf` forms `1 - nu/(nu+t^2)` there and would lose digits.
//! * 95% interval: `mean +- q * sd / sqrt(n)`, `q` = `StudentsT::inverse_cdf(0.975)`
//!   polished by two Newton steps on statrs' `cdf`/`pdf` (statrs' own AS 64 inversion is
//!   good to ~1e-12 relative up to nu = 1e4, but only ~1e-5 at nu = 1e6).
//! * Floor: statrs evaluates the tail as `exp(...)`, which underflows below
//!   `f64::MIN_POSITIVE`; p-values below [`P_FLOOR`] are therefore reported as `P_FLOOR`
//!   and printed by [`format_p`] as `p<1e-300`.
//!
//! Everything is a pure function of its inputs (fixed operation order and iteration counts),
//! so output is bit-reproducible on one platform. No function here panics.

use statrs::distribution::{Continuous, ContinuousCDF, StudentsT};
use statrs::function::beta::checked_beta_reg;

/// Smallest non-zero p-value [`paired_t_test`] reports; a smaller true p is stored as
/// `P_FLOOR`, read "p <= 1e-300". Above it p is within 3e-11 relative of the exact tail
/// (measured for nu <= 1e4 against the old hand-written module, itself within 7e-14 of
/// mpmath); below it statrs' tail goes subnormal, then 0. p = 0 only for constant differences.
pub const P_FLOOR: f64 = 1e-300;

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
    /// Two-sided p-value with `n - 1` degrees of freedom, at least [`P_FLOOR`] except in
    /// the constant-differences case (0). Print it with [`format_p`].
    pub p_value: f64,
    /// Lower end of the 95% confidence interval of the mean difference.
    pub ci95_low: f64,
    /// Upper end of the 95% confidence interval of the mean difference.
    pub ci95_high: f64,
}

/// Paired two-sided t-test of the differences `a[i] - b[i]`; None if lengths differ or n < 2.
///
/// * All differences identical (std 0): p = 1 if the difference is 0 else 0,
///   CI = `[mean, mean]`, t = 0 or +-inf.
/// * Any input NaN or infinite: every floating-point field is NaN.
/// * Finite inputs: no field is NaN. Differences that overflow `f64` are handled on a
///   power-of-two rescaling of the data (t and p are scale free); only `mean_diff`,
///   `std_diff` and the interval ends can come out infinite, when their true value is.
/// * `p_value` is clamped below at [`P_FLOOR`].
#[must_use]
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<PairedTest> {
    let n = a.len();
    if b.len() != n || n < 2 {
        return None;
    }
    let nan = PairedTest {
        n,
        mean_diff: f64::NAN,
        std_diff: f64::NAN,
        t: f64::NAN,
        p_value: f64::NAN,
        ci95_low: f64::NAN,
        ci95_high: f64::NAN,
    };
    if a.iter().chain(b).any(|x| !x.is_finite()) {
        return Some(nan);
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
        let (t, p_value) = if d[0] == 0.0 {
            (0.0, 1.0)
        } else {
            (f64::INFINITY.copysign(d[0]), 0.0)
        };
        return Some(PairedTest {
            n,
            mean_diff: m,
            std_diff: 0.0,
            t,
            p_value,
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
    let Ok(dist) = StudentsT::new(0.0, 1.0, nu) else {
        return Some(nan); // unreachable: nu >= 1
    };
    let se = s / (n as f64).sqrt();
    let mut t = m / se;
    if t.is_nan() {
        // Only reachable if rounding made a non-constant sample's deviation exactly zero
        // while its mean is zero too; call it no evidence of a difference.
        t = 0.0;
    }
    let half = quantile_975(&dist) * se;
    Some(PairedTest {
        n,
        mean_diff: scale_pow2(m, exp),
        std_diff: scale_pow2(s, exp),
        t,
        p_value: two_sided_p(&dist, t, nu).max(P_FLOOR),
        ci95_low: scale_pow2(m - half, exp),
        ci95_high: scale_pow2(m + half, exp),
    })
}

/// A p-value for a report: `format!("p={p:.decimals$e}")` (`p=1.23e-4`, `p=NaN`), but
/// `p<1e-300` at or below [`P_FLOOR`], including the exact 0 of constant differences.
#[must_use]
pub fn format_p(p: f64, decimals: usize) -> String {
    if p <= P_FLOOR {
        format!("p<{P_FLOOR:e}")
    } else {
        format!("p={p:.decimals$e}")
    }
}

/// `P(|T| > |t|)`, finite `t`: the tail `I_x(nu/2, 1/2)`, `x = nu/(nu+t^2)`, where statrs
/// sums its fraction directly (`x < (a+1)/(a+b+2)`), else 1 minus the central mass
/// `I_{1-x}(1/2, nu/2)` with `1 - x` formed as `t^2/(nu+t^2)`, without cancellation.
pub(crate) fn two_sided_p(dist: &StudentsT, t: f64, nu: f64) -> f64 {
    let tt = t * t;
    let a = 0.5 * nu;
    if nu / (nu + tt) < (a + 1.0) / (a + 2.5) {
        2.0 * dist.cdf(-t.abs())
    } else {
        1.0 - checked_beta_reg(0.5, a, tt / (nu + tt)).unwrap_or(f64::NAN)
    }
}

/// The 0.975 quantile of `dist`: statrs' inversion plus two Newton steps on its CDF.
pub(crate) fn quantile_975(dist: &StudentsT) -> f64 {
    let mut q = dist.inverse_cdf(0.975);
    for _ in 0..2 {
        q -= (dist.cdf(q) - 0.975) / dist.pdf(q);
    }
    q
}

// Moments (kept from the hand-written module: statrs' running mean overflows near f64::MAX).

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

#[cfg(test)]
mod tests;
