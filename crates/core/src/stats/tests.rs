//! Tests of `stats`: known answers from scipy, degenerate inputs, and the p-value floor.

use super::*;

/// Asserts `|got - want| <= rel * |want| + abs`.
fn close(got: f64, want: f64, rel: f64, abs: f64, what: &str) {
    let err = (got - want).abs();
    assert!(
        err <= rel * want.abs() + abs,
        "{what}: got {got:e}, want {want:e}, error {err:e} (rel tol {rel:e}, abs tol {abs:e})"
    );
}

/// Paired samples from integer arithmetic, written with exactly the same float operations
/// as `gen` in `ref/make_refs.py`, so scipy saw bit-identical inputs.
fn gen_pair(n: u64, seed: u64, effect: f64, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for i in 0..n {
        let u = ((i * 7919 + seed * 104_729) % 10007) as f64 / 10007.0;
        let v = ((i * 15_485_863 + seed * 7) % 10009) as f64 / 10009.0;
        a.push(u + (effect + (v - 0.5) * scale));
        b.push(u);
    }
    (a, b)
}

enum Input {
    Lit(&'static [f64], &'static [f64]),
    /// `gen_pair(n, seed, effect, scale)`.
    Gen(u64, u64, f64, f64),
}

const INPUTS: [(&str, Input); 13] = [
    ("n2", Input::Lit(&[1.0, 2.0], &[0.5, 1.25])),
    ("n3_neg", Input::Lit(&[0.1, 0.4, 0.35], &[0.3, 0.5, 0.9])),
    ("n3_t0", Input::Lit(&[1.0, -1.0, 0.25], &[0.0, 0.0, 0.2495])),
    (
        "n8_old",
        Input::Lit(
            &[0.82, 0.61, 0.93, 0.77, 0.88, 0.70, 0.95, 0.66],
            &[0.75, 0.64, 0.81, 0.70, 0.86, 0.61, 0.90, 0.69],
        ),
    ),
    ("n12_mod", Input::Gen(12, 1, 0.05, 0.2)),
    ("n12_neg", Input::Gen(12, 2, -0.3, 0.4)),
    ("n50_t0", Input::Gen(50, 3, 0.0004, 1.0)),
    ("n50_neg", Input::Gen(50, 4, -0.2, 1.0)),
    ("n50_big", Input::Gen(50, 5, 1.0, 0.1)),
    ("n200_mod", Input::Gen(200, 6, 0.05, 1.0)),
    ("n200_neg", Input::Gen(200, 7, -0.1, 1.0)),
    ("n200_big", Input::Gen(200, 8, 0.5, 0.1)),
    ("n200_huge", Input::Gen(200, 9, 3.0, 0.1)),
];

// Known answers from scipy 1.14.1 (numpy 2.2.6, Python 3.11), by `ref/make_refs.py`:
// r = scipy.stats.ttest_rel(a, b); (mean(a - b), std(a - b, ddof=1), r.statistic, r.pvalue,
// r.confidence_interval(0.95).low, .high). The comments give the 60-digit mpmath 1.3.0
// two-sided tail at scipy's t, which scipy's p matches to 1e-13 relative (it underflows to
// 0 for n200_huge, whose true p is ~3e-403, below P_FLOOR).
#[rustfmt::skip]
const SCIPY_TTEST_REL: [(&str, f64, f64, f64, f64, f64, f64); 13] = [
    // n2: n=2, mpmath p(t) = 0.125666
    ("n2", 0.625, 0.1767766952966369, 5.0, 0.12566591637800234, -0.9632755920540119, 2.213275592054012),
    // n3_neg: n=3, mpmath p(t) = 0.173432
    ("n3_neg", -0.2833333333333333, 0.23629078131263045, -2.076880554057188, 0.1734317148452642, -0.8703121741237148, 0.3036455074570481),
    // n3_t0: n=3, mpmath p(t) = 0.999796
    ("n3_t0", 0.00016666666666666682, 1.000000041666666, 0.00028867512256668327, 0.9997958758675258, -2.4839711485586147, 2.4843044818919484),
    // n8_old: n=8, mpmath p(t) = 0.052233
    ("n8_old", 0.045, 0.05451081150953973, 2.3349353474824692, 0.05223296318320154, -0.0005721788769888908, 0.09057217887698889),
    // n12_mod: n=12, mpmath p(t) = 0.0311464
    ("n12_mod", 0.046681320145202654, 0.06548112965608636, 2.4695486678539385, 0.03114639140054851, 0.005076595269722248, 0.08828604502068306),
    // n12_neg: n=12, mpmath p(t) = 5.77941e-6
    ("n12_neg", -0.30635761148299867, 0.1309622593121727, -8.1035093798917, 5.7794107672294315e-06, -0.38956706123395946, -0.2231481617320379),
    // n50_t0: n=50, mpmath p(t) = 0.833083
    ("n50_t0", -0.008775741832350876, 0.2928796487850715, -0.21187496588919907, 0.833083428923326, -0.09201121705576196, 0.07445973339106021),
    // n50_neg: n=50, mpmath p(t) = 6.90044e-6
    ("n50_neg", -0.20847637126586072, 0.2928796487850715, -5.0332980270484535, 6.9004435951499976e-06, -0.2917118464892718, -0.12524089604244965),
    // n50_big: n=50, mpmath p(t) = 5.19055e-77
    ("n50_big", 0.9992222999300631, 0.02928796487850716, 241.2447799375331, 5.190545165547661e-77, 0.990898752407722, 1.0075458474524042),
    // n200_mod: n=200, mpmath p(t) = 0.0158413
    ("n200_mod", 0.04983914476970726, 0.2896498079947121, 2.4333934470166425, 0.015841264601455667, 0.009450843482502767, 0.09022744605691174),
    // n200_neg: n=200, mpmath p(t) = 2.41692e-6
    ("n200_neg", -0.09946148466380256, 0.2896498079947121, -4.8562014081459735, 2.416920144796e-06, -0.13984978595100706, -0.05907318337659807),
    // n200_big: n=200, mpmath p(t) = 1.84299e-248
    ("n200_big", 0.4996237885902687, 0.028961924331870587, 243.9667785234317, 1.84298948370015e-248, 0.49558538465045265, 0.5036621925300847),
    // n200_huge: n=200, mpmath p(t) = 3.13853e-403
    ("n200_huge", 2.9996937256469174, 0.028961924331870594, 1464.7533434465515, 0.0, 2.995655321707101, 3.0037321295867336),
];

// scipy 1.14.1 scipy.stats.t.ppf(0.975, nu), as (nu, quantile); scipy's ppf is itself good
// to about 4e-11 relative.
const SCIPY_T_PPF_975: [(f64, f64); 8] = [
    (1.0, 12.706204736432095),
    (2.0, 4.302652729696142),
    (3.0, 3.182446305284263),
    (11.0, 2.200985160082949),
    (49.0, 2.0095752371292397),
    (199.0, 1.971956544249395),
    (1000.0, 1.9623390808264074),
    (10000.0, 1.960201239890626),
];

fn input(name: &str) -> (Vec<f64>, Vec<f64>) {
    match INPUTS.iter().find(|(n, _)| *n == name).map(|(_, i)| i) {
        Some(Input::Lit(a, b)) => (a.to_vec(), b.to_vec()),
        Some(&Input::Gen(n, seed, effect, scale)) => gen_pair(n, seed, effect, scale),
        None => panic!("no input {name}"),
    }
}

#[test]
fn paired_test_matches_scipy_ttest_rel() {
    for &(name, mean, sd, t, p, lo, hi) in &SCIPY_TTEST_REL {
        let (a, b) = input(name);
        let r = paired_t_test(&a, &b).expect("valid input");
        assert_eq!(r.n, a.len());
        close(
            r.mean_diff,
            mean,
            1e-12,
            1e-16,
            &format!("{name} mean_diff"),
        );
        close(r.std_diff, sd, 1e-12, 0.0, &format!("{name} std_diff"));
        close(r.t, t, 1e-11, 0.0, &format!("{name} t"));
        if p > 1e-12 {
            close(r.p_value, p, 1e-9, 0.0, &format!("{name} p"));
        } else if p > P_FLOOR {
            close(r.p_value, p, 1e-6, 0.0, &format!("{name} tiny p"));
        } else {
            assert_eq!(r.p_value, P_FLOOR, "{name}: p below the floor");
        }
        // Interval ends to 1e-9 of the half-width (an end may sit near 0).
        let half = 0.5 * (hi - lo);
        close(r.ci95_low, lo, 0.0, 1e-9 * half, &format!("{name} ci low"));
        close(
            r.ci95_high,
            hi,
            0.0,
            1e-9 * half,
            &format!("{name} ci high"),
        );
        // Swapping the arms negates everything but the p-value.
        let s = paired_t_test(&b, &a).expect("valid input");
        assert_eq!((s.t, s.p_value), (-r.t, r.p_value), "{name} swapped");
        close(s.ci95_low, -r.ci95_high, 0.0, 1e-15 * half, "swapped ci");
    }
}

#[test]
fn quantile_matches_scipy_t_ppf() {
    for &(nu, want) in &SCIPY_T_PPF_975 {
        let dist = StudentsT::new(0.0, 1.0, nu).expect("valid nu");
        close(
            quantile_975(&dist),
            want,
            1e-10,
            0.0,
            &format!("q(0.975, {nu})"),
        );
    }
}

#[test]
fn p_near_one_keeps_precision() {
    // |t| tiny: p = 1 - I_{t^2/(nu+t^2)}(1/2, nu/2); against the normal-like small-t
    // expansion p ~ 1 - 2 t f(0) for nu = 1 (Cauchy: f(0) = 1/pi, p = 1 - 2 atan(t)/pi).
    let dist = StudentsT::new(0.0, 1.0, 1.0).expect("valid nu");
    for t in [1e-12, 1e-8, 1e-4, 0.3] {
        let want = 1.0 - 2.0 * f64::atan(t) / std::f64::consts::PI;
        close(
            two_sided_p(&dist, t, 1.0),
            want,
            1e-15,
            0.0,
            &format!("Cauchy p({t})"),
        );
    }
    assert_eq!(two_sided_p(&dist, 0.0, 1.0), 1.0);
}

#[test]
fn p_value_has_no_cancellation() {
    // A huge, consistent effect: t ~ 2e3 with 29 degrees of freedom gives p ~ 2e-76, which
    // must come out positive and equal to the two tails of the t distribution.
    let a: Vec<f64> = (0..30).map(|i| 10.0 + 0.001 * f64::from(i % 7)).collect();
    let b: Vec<f64> = (0..30).map(|i| 9.0 + 0.001 * f64::from(i % 5)).collect();
    let r = paired_t_test(&a, &b).expect("valid input");
    assert!(
        r.t > 100.0 && r.p_value > 1e-300 && r.p_value < 1e-40,
        "{r:?}"
    );
    // mpmath 1.3.0 at 60 digits on the same f64 inputs: t = 2065.99358416127483 and
    // p = I_{nu/(nu+t^2)}(nu/2, 1/2) = 1.70996556042953011e-76 at that t (at the computed t,
    // within 1e-13 relative, p moves by at most ~3e-12 relative: d ln p / d ln t ~ -nu).
    close(r.t, 2065.9935841612746, 1e-13, 0.0, "t");
    close(r.p_value, 1.70996556042953e-76, 1e-11, 0.0, "p");
    let dist = StudentsT::new(0.0, 1.0, 29.0).expect("valid nu");
    let half = quantile_975(&dist) * r.std_diff / 30f64.sqrt();
    close(r.ci95_low, r.mean_diff - half, 1e-15, 0.0, "ci low");
    close(r.ci95_high, r.mean_diff + half, 1e-15, 0.0, "ci high");
}

/// Two-sided p-values against independent references: the 0.05 critical values of t tables
/// (scipy.stats.t.ppf(0.975, nu)) and the closed forms of nu = 2 (p = 1 - t / sqrt(t^2 + 2),
/// far in the tail where 1 - x would cancel) and nu = 1 (p = 2 atan(1/t) / pi). The values
/// are mpmath 1.3.0's I_{nu/(nu+t^2)}(nu/2, 1/2) at 50 digits, at the f64 t given.
#[test]
fn p_matches_independent_reference_values() {
    #[rustfmt::skip]
    let cases: [(f64, f64, f64); 7] = [
        (10.0, 2.228_138_851_986, 0.05000000000002329),
        (30.0, 2.042_272_456_301, 0.05000000000002507),
        (10.0, 2.0, 0.07338803477074037),
        (2.0, 1e3, 9.999985000025e-07),
        (2.0, 1e10, 1e-20),
        (2.0, 1e100, 1e-200),
        (1.0, 1e10, 6.366197723675813e-11),
    ];
    for (nu, t, want) in cases {
        let dist = StudentsT::new(0.0, 1.0, nu).expect("valid nu");
        close(
            two_sided_p(&dist, t, nu),
            want,
            1e-11,
            0.0,
            &format!("p({t}, nu = {nu})"),
        );
        close(
            two_sided_p(&dist, -t, nu),
            want,
            1e-11,
            0.0,
            &format!("p(-{t}, nu = {nu})"),
        );
    }
}

#[test]
fn p_floor_and_format() {
    // Differences of 1 +- 1e-12: t ~ 1e12, the true p is far below the floor.
    let a: Vec<f64> = (0..50).map(|i| 1.0 + 1e-12 * f64::from(i % 3)).collect();
    let b = vec![0.0; 50];
    let r = paired_t_test(&a, &b).expect("valid input");
    assert!(r.t > 1e11, "{r:?}");
    assert_eq!(r.p_value, P_FLOOR);
    assert_eq!(format_p(r.p_value, 1), "p<1e-300");
    assert_eq!(format_p(0.0, 2), "p<1e-300");
    assert_eq!(format_p(0.052232963, 1), "p=5.2e-2");
    assert_eq!(format_p(0.052232963, 2), "p=5.22e-2");
    assert_eq!(format_p(1.0, 2), "p=1.00e0");
    assert_eq!(format_p(3.2e-250, 1), "p=3.2e-250");
    assert_eq!(format_p(f64::NAN, 1), "p=NaN");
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
fn paired_test_degenerate_inputs() {
    assert_eq!(paired_t_test(&[1.0, 2.0], &[1.0]), None);
    assert_eq!(paired_t_test(&[1.0], &[0.0]), None);
    assert_eq!(paired_t_test(&[], &[]), None);

    // All differences equal.
    let r = paired_t_test(&[1.5, 2.5, 3.5], &[1.0, 2.0, 3.0]).expect("valid input");
    assert_eq!(
        (r.mean_diff, r.std_diff, r.t, r.p_value),
        (0.5, 0.0, f64::INFINITY, 0.0)
    );
    assert_eq!((r.ci95_low, r.ci95_high), (0.5, 0.5));
    let r = paired_t_test(&[1.0, 2.0, 3.0], &[1.5, 2.5, 3.5]).expect("valid input");
    assert_eq!((r.t, r.p_value), (f64::NEG_INFINITY, 0.0));
    let r = paired_t_test(&[4.0, 5.0], &[4.0, 5.0]).expect("valid input");
    assert_eq!(
        (r.mean_diff, r.std_diff, r.t, r.p_value),
        (0.0, 0.0, 0.0, 1.0)
    );
    assert_eq!((r.ci95_low, r.ci95_high), (0.0, 0.0));

    // Non-finite inputs give NaN fields, not a panic.
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let r = paired_t_test(&[1.0, bad, 3.0], &[0.0, 1.0, 2.0]).expect("valid lengths");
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
            let r = paired_t_test(&a, &b).expect("valid input");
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
    let base = paired_t_test(&a, &b).expect("valid input");
    for e in [-1000, -600, -3, 5, 600, 1023] {
        let k = scale_pow2(1.0, e);
        let sa: Vec<f64> = a.iter().map(|x| x * k).collect();
        let sb: Vec<f64> = b.iter().map(|x| x * k).collect();
        let r = paired_t_test(&sa, &sb).expect("valid input");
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
    let r = paired_t_test(&a, &b).expect("valid input");
    assert!(
        r.t.is_finite() && r.t > 0.0 && r.p_value > 0.0 && r.p_value < 1.0,
        "{r:?}"
    );
    assert_eq!(r.mean_diff, f64::INFINITY); // the true mean difference is ~1.7 * MAX
}
