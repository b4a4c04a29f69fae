//! Valid but unusual inputs: rewards near the range of f64, horizons far past what f64
//! resolves, SPIRL steps lost in rounding, parameters that would make a loop unbounded, and
//! MDPs whose band is as wide as the matrix.

use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::band::BandOrdering;
use ilirl_core::irl::occupancy::{
    Horizon, feature_expectation, feature_expectation_mc, features_from_each_start, resolved_steps,
    try_feature_expectation, visitation_finite, visitation_infinite, visitation_series,
};
use ilirl_core::irl::soft_vi::{MAX_ITER_LIMIT, fill_policy_matrix};
use ilirl_core::irl::{IrlError, Optimizer, SoftMethod, SoftSolver, SoftViParams, optimal_policy};
use ilirl_core::mdp::{Mdp, MdpBuilder, grid};
use ilirl_core::seed;
use ilirl_core::teach::train::MAX_MC_ROLLOUTS;
use ilirl_core::teach::{FeatureEstimate, LearnerStart, Strategy, TrainConfig, train};
use ndarray::Array3;
use rand::Rng;

use crate::common::{Shape, random_mdp, random_weights, shaped_mdp};

fn params(method: SoftMethod) -> ilirl_core::irl::SoftVi {
    SoftViParams {
        method,
        ..SoftViParams::default()
    }
    .check()
    .unwrap()
}

/// max_s |B(V)(s) - V(s)| / max(1, ||V||), computed independently with std's exp and ln.
fn relative_bellman_residual(mdp: &Mdp, r: &[f64], v: &[f64]) -> f64 {
    let a = mdp.n_actions();
    let scale = v.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    (0..mdp.n_states())
        .map(|s| {
            let q: Vec<f64> = mdp
                .available_actions(s)
                .map(|b| {
                    let ev: f64 = mdp.transitions(s, b).map(|(t, p)| p * v[t]).sum();
                    r[s * a + b] + mdp.gamma() * ev
                })
                .collect();
            let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let b = m + q.iter().map(|x| (x - m).exp()).sum::<f64>().ln();
            (b - v[s]).abs() / scale
        })
        .fold(0.0, f64::max)
}

/// Weights of 1e6 used to give "did not converge": the absolute tolerance 1e-9 * (1 - gamma)
/// lies below one ulp of values ~1e7. The floor relative to ||V|| lets both methods and the
/// hard value iteration converge, to f64's resolution.
#[test]
fn large_weights_converge_with_a_relative_tolerance() {
    let grid = grid::gridworld().unwrap();
    let mut mdps = vec![grid.clone(), grid.with_slip(0.2).unwrap()];
    for (i, shape) in [
        Shape::Random,
        Shape::Dense,
        Shape::ChainBoth,
        Shape::SelfLoops,
    ]
    .into_iter()
    .enumerate()
    {
        mdps.push(shaped_mdp(
            shape,
            5 + i as u64,
            20,
            3,
            3,
            [0.9, 0.99][i % 2],
        ));
    }
    for (i, mdp) in mdps.iter().enumerate() {
        for scale in [1e6, 1e9, 1e12] {
            let w: Vec<f64> = random_weights(i as u64, mdp.n_features())
                .iter()
                .map(|x| scale * x)
                .collect();
            let r = mdp.reward(&w);
            let mut values = Vec::new();
            for method in [SoftMethod::Newton, SoftMethod::Sweeps] {
                let mut solver = SoftSolver::new(mdp, params(method));
                solver
                    .solve(&r)
                    .unwrap_or_else(|e| panic!("mdp {i}, weights {scale:e}, {method:?}: {e}"));
                let res = relative_bellman_residual(mdp, &r, solver.value());
                assert!(
                    res < 1e-12,
                    "mdp {i}, {scale:e}, {method:?}: residual {res:e}"
                );
                let total: f64 = solver.policy().iter().sum();
                assert!((total - mdp.n_states() as f64).abs() < 1e-9);
                values.push(solver.value().to_vec());
            }
            let norm = values[0].iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for (x, y) in values[0].iter().zip(&values[1]) {
                assert!((x - y).abs() < 1e-11 * norm, "mdp {i}: {x} vs {y}");
            }
            optimal_policy(mdp, &r, params(SoftMethod::Newton))
                .unwrap_or_else(|e| panic!("mdp {i}, weights {scale:e}, hard VI: {e}"));
        }
    }
}

/// Weights of 1e308 used to "converge" to infinite (printed as null) values: a value,
/// policy, reward or feature expectation that is not finite is an error value.
#[test]
fn overflowing_weights_are_an_error() {
    let grid = grid::gridworld().unwrap();
    // Features that make every reward at least 0.5 * scale (the grid's sum to 1).
    let one_state = MdpBuilder {
        n_states: 1,
        n_actions: 2,
        gamma: 0.9,
        features: Array3::from_elem((1, 2, 2), 1.0),
        transitions: vec![(0, 0, 0, 1.0), (0, 1, 0, 1.0)],
        start: vec![1.0],
    }
    .build()
    .unwrap();
    let positive = {
        let m = random_mdp(3, 12, 3, 2, 0.9);
        MdpBuilder {
            n_states: 12,
            n_actions: 3,
            gamma: 0.9,
            features: m.features().mapv(|x| 0.6 + 0.4 * x.abs()),
            transitions: m.transition_list(),
            start: m.start().to_vec(),
        }
        .build()
        .unwrap()
    };
    let mdps = [grid.clone(), positive, one_state];
    for (i, mdp) in mdps.iter().enumerate() {
        for scale in [1e308, f64::MAX] {
            let w: Vec<f64> = (0..mdp.n_features())
                .map(|k| if k % 2 == 0 { scale } else { 0.5 * scale })
                .collect();
            let r = mdp.reward(&w);
            for method in [SoftMethod::Newton, SoftMethod::Sweeps] {
                let mut solver = SoftSolver::new(mdp, params(method));
                let err = solver
                    .solve(&r)
                    .expect_err(&format!("mdp {i}, {scale:e}, {method:?}: no answer"));
                assert!(
                    matches!(err, IrlError::NonFiniteResult { .. }),
                    "mdp {i}, {scale:e}, {method:?}: {err}"
                );
                assert!(err.to_string().contains("not a finite number"), "{err}");
                // The solver recovers for a sensible reward (no warm start from infinity).
                solver
                    .solve(&mdp.reward(&random_weights(1, mdp.n_features())))
                    .unwrap();
                assert!(solver.value().iter().all(|v| v.is_finite()));
            }
            let hard = optimal_policy(mdp, &r, params(SoftMethod::Newton));
            assert!(
                matches!(hard, Err(IrlError::NonFiniteResult { .. })),
                "mdp {i}, {scale:e}: {hard:?}"
            );
        }
    }
    // Non-finite rewards and rewards of the wrong length.
    let mdp = &mdps[1];
    let mut r = mdp.reward(&[1.0, -1.0]);
    let mut solver = SoftSolver::new(mdp, params(SoftMethod::Newton));
    assert!(matches!(
        solver.solve(&r[1..]),
        Err(IrlError::RewardLength { .. })
    ));
    r[0] = f64::NAN;
    assert!(matches!(
        solver.solve(&r),
        Err(IrlError::NonFiniteResult { index: 0, .. })
    ));
    // Features so large that the discounted sum of them overflows.
    let big = MdpBuilder {
        n_states: 2,
        n_actions: 1,
        gamma: 0.9,
        features: Array3::from_elem((2, 1, 1), 1e308),
        transitions: vec![(0, 0, 1, 1.0), (1, 0, 0, 1.0)],
        start: vec![1.0, 0.0],
    }
    .build()
    .unwrap();
    let pi = [1.0, 1.0];
    for horizon in [Horizon::Finite(10), Horizon::Infinite] {
        assert!(matches!(
            try_feature_expectation(&big, &pi, big.start(), horizon),
            Err(IrlError::NonFiniteResult { index: 0, .. })
        ));
    }
    assert!(try_feature_expectation(&big, &pi, big.start(), Horizon::Finite(1)).is_ok());
}

/// A 3-state MDP with horizon 10^9 returns at once, with the same bits as any horizon past
/// the point where gamma^t no longer changes the sum (forward, backward, by diagonal and by
/// gather), and agrees with the infinite-horizon solve.
#[test]
fn long_horizons_stop_where_f64_stops_resolving_them() {
    let chain = shaped_mdp(Shape::ChainBoth, 2, 3, 3, 2, 0.9);
    let mdps = [
        chain,
        random_mdp(4, 3, 2, 2, 0.9),
        random_mdp(5, 9, 3, 3, 0.99),
        grid::gridworld().unwrap().with_slip(0.1).unwrap(),
    ];
    for (i, mdp) in mdps.iter().enumerate() {
        let gamma = mdp.gamma();
        let cut = resolved_steps(gamma);
        let mut solver = SoftSolver::new(mdp, params(SoftMethod::Newton));
        solver
            .solve(&mdp.reward(&random_weights(9, mdp.n_features())))
            .unwrap();
        let pi = solver.policy();
        let mut p = vec![0.0; mdp.policy_pattern().1.len()];
        fill_policy_matrix(mdp, pi, &mut p);
        let mut one_hot = vec![0.0; mdp.n_states()];
        one_hot[mdp.n_states() - 1] = 1.0;
        let starts = [mdp.start(), &one_hot];
        // Past the cut (which moves out by ln(n) / (1 - gamma) for a spread-out start).
        let moderate = 2 * cut + 100;
        let far = visitation_finite(mdp, &p, &starts, 1_000_000_000);
        let near = visitation_finite(mdp, &p, &starts, moderate);
        let bits =
            |x: &[Vec<f64>]| -> Vec<u64> { x.iter().flatten().map(|v| v.to_bits()).collect() };
        assert_eq!(bits(&far), bits(&near), "mdp {i}: visitation");
        let inf = visitation_infinite(mdp, &p, mdp.start());
        for (x, y) in far[0].iter().zip(&inf) {
            assert!((x - y).abs() < 1e-12 / (1.0 - gamma), "mdp {i}: {x} vs {y}");
        }
        let mu_far = feature_expectation(mdp, pi, mdp.start(), Horizon::Finite(usize::MAX));
        let mu_near = feature_expectation(mdp, pi, mdp.start(), Horizon::Finite(moderate));
        assert_eq!(mu_far, mu_near, "mdp {i}: feature expectation");
        let each_far = features_from_each_start(mdp, pi, &p, 1_000_000_000);
        let each_near = features_from_each_start(mdp, pi, &p, moderate);
        assert_eq!(each_far, each_near, "mdp {i}: backward recursion");
        let mu_inf = feature_expectation(mdp, pi, mdp.start(), Horizon::Infinite);
        let d = mdp.n_features();
        for k in 0..d {
            let mixed: f64 = (0..mdp.n_states())
                .map(|s| mdp.start()[s] * each_far[s * d + k])
                .sum();
            assert!(
                (mixed - mu_inf[k]).abs() < 1e-11 / (1.0 - gamma),
                "mdp {i}: {mixed} vs {}",
                mu_inf[k]
            );
        }
        // Monte-Carlo samples at most the resolved steps per trajectory.
        assert_eq!(Horizon::Finite(1_000_000_000).sampled_steps(gamma), cut);
        let mut rng = seed::stream(1, "mc", 0);
        let mc =
            feature_expectation_mc(mdp, pi, mdp.start(), Horizon::Finite(1 << 40), 20, &mut rng);
        assert!(mc.iter().all(|x| x.is_finite()));
    }
    // The paper's horizons (20 and 40 steps at gamma 0.9) are far from the cut.
    assert!(resolved_steps(0.9) > 300);
}

/// spirl-1e-300 used to hang: lambda + step == lambda. SPIRL then sets lambda to the smallest
/// loss (the rounding of lambda + k * step) and finishes, each demonstration used once.
#[test]
fn spirl_with_a_step_lost_in_rounding_finishes() {
    let sv = SoftViParams {
        tol: 1e-8,
        ..Default::default()
    }
    .check()
    .unwrap();
    let task = build_task(EnvName::Hanoi, Variant::default(), sv, 0).unwrap();
    let config = TrainConfig {
        soft_vi: sv,
        estimate: FeatureEstimate::Exact,
        rate: Optimizer::InverseT,
        learner_start: LearnerStart::Minibatch,
        keep_weights: false,
        ..TrainConfig::default()
    };
    let w0 = ilirl_core::teach::initial_weights(0, 0, task.mdp.n_features());
    let strategy = Strategy::parse("spirl-1e-300").unwrap();
    let h = train(
        &task,
        strategy,
        w0,
        &config,
        &mut seed::stream(0, "o", 0),
        &mut seed::stream(0, "r", 0),
    )
    .unwrap();
    let mut used: Vec<usize> = h.taken.iter().flatten().copied().collect();
    used.sort_unstable();
    assert_eq!(used, (0..task.n_demos()).collect::<Vec<_>>());
    assert!(
        h.lambda.windows(2).all(|l| l[0] <= l[1]),
        "lambda never shrinks"
    );
    assert!(h.taken.iter().all(|t| !t.is_empty()));
}

/// Loops a parameter controls are bounded: Monte-Carlo rollouts (10^12 used to hang),
/// max_iter, and SPIRL's step, each validated with an error naming it.
#[test]
fn loop_parameters_are_validated() {
    let sv = SoftViParams {
        tol: 1e-8,
        ..Default::default()
    }
    .check()
    .unwrap();
    let task = build_task(EnvName::Hanoi, Variant::default(), sv, 0).unwrap();
    let w0 = ilirl_core::teach::initial_weights(0, 0, task.mdp.n_features());
    for rollouts in [0, MAX_MC_ROLLOUTS + 1, 1_000_000_000_000] {
        let config = TrainConfig {
            soft_vi: sv,
            estimate: FeatureEstimate::MonteCarlo { rollouts },
            rate: Optimizer::InverseT,
            learner_start: LearnerStart::Minibatch,
            keep_weights: false,
            ..TrainConfig::default()
        };
        let err = train(
            &task,
            Strategy::Batch,
            w0.clone(),
            &config,
            &mut seed::stream(0, "o", 0),
            &mut seed::stream(0, "r", 0),
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                IrlError::Parameter {
                    name: "Monte-Carlo rollouts",
                    ..
                }
            ),
            "{rollouts}: {err}"
        );
    }
    let config = TrainConfig {
        soft_vi: sv,
        estimate: FeatureEstimate::Exact,
        rate: Optimizer::InverseT,
        learner_start: LearnerStart::Minibatch,
        keep_weights: false,
        ..TrainConfig::default()
    };
    for lambda_step in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = train(
            &task,
            Strategy::SelfPaced { lambda_step },
            w0.clone(),
            &config,
            &mut seed::stream(0, "o", 0),
            &mut seed::stream(0, "r", 0),
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                IrlError::Parameter {
                    name: "SPIRL lambda step",
                    ..
                }
            ),
            "{err}"
        );
    }
    for max_iter in [0, MAX_ITER_LIMIT + 1, usize::MAX] {
        let p = SoftViParams {
            max_iter,
            ..Default::default()
        }
        .check();
        assert!(
            matches!(
                p,
                Err(IrlError::Parameter {
                    name: "max_iter",
                    ..
                })
            ),
            "{max_iter}"
        );
    }
    assert!(
        SoftViParams {
            max_iter: MAX_ITER_LIMIT,
            ..Default::default()
        }
        .check()
        .is_ok()
    );
}

/// An MDP of `n` states and 5 actions whose 1-3 successors per pair are random (the band is
/// as wide as the matrix) or within `local` states of the state.
fn successor_mdp(seed: u64, n: usize, local: Option<usize>) -> Mdp {
    let mut rng = seed::stream(seed, "wide-band", 0);
    let (a, d) = (5, 3);
    let features = Array3::from_shape_fn((n, a, d), |_| rng.gen_range(-1.0..1.0));
    let mut transitions = Vec::new();
    for s in 0..n {
        for b in 0..a {
            let k = rng.gen_range(1..=3);
            for _ in 0..k {
                let t = match local {
                    None => rng.gen_range(0..n),
                    Some(w) => rng.gen_range(s.saturating_sub(w)..(s + w + 1).min(n)),
                };
                transitions.push((s, b, t, 1.0 / k as f64));
            }
        }
    }
    MdpBuilder {
        n_states: n,
        n_actions: a,
        gamma: 0.9,
        features,
        transitions,
        start: vec![1.0 / n as f64; n],
    }
    .build()
    .unwrap()
}

/// A 20k-state MDP with random successors used to run to 5.8 GB: its band is as wide as the
/// matrix. The band's memory and work are estimated first; past the budget the solver runs
/// the sweeps and says so, the occupancy the truncated series, and both agree with the band
/// solve where it fits.
#[test]
fn wide_band_mdps_fall_back_to_sweeps() {
    let wide = successor_mdp(1, 3000, None);
    let (row_start, cols) = wide.policy_pattern();
    let ordering = BandOrdering::for_pattern(wide.n_states(), row_start, cols);
    let sweeps_work = 300 * (wide.n_states() * 5 + wide.n_transitions()) as u64;
    assert!(
        !ordering.worth_factoring(sweeps_work),
        "{:?}: {} bytes, {} multiply-adds",
        ordering.bandwidths(),
        ordering.lu_bytes(),
        ordering.factor_work()
    );
    // 20k states with random successors: ~6 GiB of band, refused on memory alone.
    let huge = successor_mdp(2, 20_000, None);
    let (row_start, cols) = huge.policy_pattern();
    let ordering = BandOrdering::for_pattern(huge.n_states(), row_start, cols);
    assert!(ordering.lu_bytes() > 1 << 32, "{}", ordering.lu_bytes());
    assert!(!ordering.worth_factoring(u64::MAX));
    let r = huge.reward(&random_weights(2, 3));
    let mut solver = SoftSolver::new(&huge, params(SoftMethod::Newton));
    solver.solve(&r).unwrap();
    assert_eq!(solver.stats().method, SoftMethod::Sweeps);
    assert!(relative_bellman_residual(&huge, &r, solver.value()) < 1e-9);
    let w = random_weights(2, 3);
    let r = wide.reward(&w);
    let mut solver = SoftSolver::new(&wide, params(SoftMethod::Newton));
    solver.solve(&r).unwrap();
    assert_eq!(solver.stats().method, SoftMethod::Sweeps);
    assert_eq!(solver.stats().factorisations, 0);
    assert_eq!(solver.totals().method, SoftMethod::Sweeps);
    assert!(relative_bellman_residual(&wide, &r, solver.value()) < 1e-9);
    let mut p = vec![0.0; wide.policy_pattern().1.len()];
    fill_policy_matrix(&wide, solver.policy(), &mut p);
    let mass: f64 = visitation_infinite(&wide, &p, wide.start()).iter().sum();
    assert!((mass - 10.0).abs() < 1e-10, "{mass}");
    // The same size with local successors keeps the banded Newton solve.
    let local = successor_mdp(1, 3000, Some(4));
    let mut solver = SoftSolver::new(&local, params(SoftMethod::Newton));
    solver.solve(&local.reward(&w)).unwrap();
    assert_eq!(solver.stats().method, SoftMethod::Newton);
    assert!(solver.stats().factorisations > 0);
    // On a small random-successor instance the band fits: the fallbacks agree with it.
    let small = successor_mdp(3, 60, None);
    let r = small.reward(&w);
    let mut newton = SoftSolver::new(&small, params(SoftMethod::Newton));
    newton.solve(&r).unwrap();
    assert_eq!(newton.stats().method, SoftMethod::Newton);
    let mut sweeps = SoftSolver::new(&small, params(SoftMethod::Sweeps));
    sweeps.solve(&r).unwrap();
    for (x, y) in newton.value().iter().zip(sweeps.value()) {
        assert!((x - y).abs() < 1e-9, "{x} vs {y}");
    }
    let mut p = vec![0.0; small.policy_pattern().1.len()];
    fill_policy_matrix(&small, newton.policy(), &mut p);
    let banded = visitation_infinite(&small, &p, small.start());
    let series = visitation_series(&small, &p, small.start());
    for (x, y) in banded.iter().zip(&series) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}
