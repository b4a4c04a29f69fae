//! Property tests of the solver on random MDPs of every shape (one state, self-loops only,
//! chains up and down, DAGs, one action, dense, random), each checked against an independent
//! dense computation: the soft value and policy (dense soft policy iteration), policy rows
//! that sum to 1, the occupancy's mass 1/(1 - gamma) and its dense solve, the finite-horizon
//! visitation and the feature expectations. Zero lower or upper bandwidths (self-loops,
//! one-way chains, triangular patterns) used to panic in the banded LU.

use ilirl_core::irl::band::BandOrdering;
use ilirl_core::irl::occupancy::{
    Horizon, feature_expectation, features_from_each_start, visitation_finite, visitation_infinite,
    visitation_series,
};
use ilirl_core::irl::soft_vi::fill_policy_matrix;
use ilirl_core::irl::{SoftMethod, SoftSolver, SoftViParams, optimal_policy};
use ilirl_core::mdp::Mdp;

use crate::common::{
    Shape, dense_soft_solve, dense_visitation, dense_visitation_finite, random_weights, shaped_mdp,
};

const SIZES: [usize; 7] = [1, 2, 3, 5, 9, 17, 33];
const GAMMAS: [f64; 3] = [0.5, 0.9, 0.99];

fn params(method: SoftMethod) -> ilirl_core::irl::SoftVi {
    SoftViParams {
        tol: 1e-12,
        max_iter: 100_000,
        method,
    }
    .check()
    .unwrap()
}

/// Every size, discount and a few seeds of `shape`.
fn check_shape(shape: Shape) {
    for (i, &n) in SIZES.iter().enumerate() {
        for (j, &gamma) in GAMMAS.iter().enumerate() {
            for seed in 0..2u64 {
                let seed = seed + 2 * (i * GAMMAS.len() + j) as u64;
                let (a, d) = (1 + seed as usize % 4, 1 + seed as usize % 3);
                let mdp = shaped_mdp(shape, seed, n, a, d, gamma);
                check_mdp(
                    &mdp,
                    seed,
                    &format!("{shape:?} n={n} gamma={gamma} seed={seed}"),
                );
            }
        }
    }
}

/// The solver's value, policy and occupancies on `mdp` against dense computations.
fn check_mdp(mdp: &Mdp, seed: u64, case: &str) {
    let (n, a, d, gamma) = (
        mdp.n_states(),
        mdp.n_actions(),
        mdp.n_features(),
        mdp.gamma(),
    );
    let w: Vec<f64> = random_weights(seed, d).iter().map(|x| 3.0 * x).collect();
    let r = mdp.reward(&w);
    let (v_dense, pi_dense) = dense_soft_solve(mdp, &r);
    let scale = 1.0 + v_dense.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for method in [SoftMethod::Newton, SoftMethod::Sweeps] {
        let mut solver = SoftSolver::new(mdp, params(method));
        solver
            .solve(&r)
            .unwrap_or_else(|e| panic!("{case} {method:?}: {e}"));
        assert_eq!(solver.stats().method, method, "{case}: a small band fits");
        for s in 0..n {
            let (v, want) = (solver.value()[s], v_dense[s]);
            assert!(
                (v - want).abs() <= 1e-9 * scale,
                "{case} {method:?}: V({s}) {v} vs {want}"
            );
            let row = &solver.policy()[s * a..(s + 1) * a];
            let total: f64 = row.iter().sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "{case}: row {s} sums to {total}"
            );
            for b in 0..a {
                if !mdp.is_available(s, b) {
                    assert_eq!(row[b], 0.0, "{case}: unavailable ({s}, {b})");
                }
                let want = pi_dense[s * a + b];
                assert!(
                    (row[b] - want).abs() < 1e-9,
                    "{case}: pi({b}|{s}) {} vs {want}",
                    row[b]
                );
            }
        }
    }
    let mut solver = SoftSolver::new(mdp, params(SoftMethod::Newton));
    solver.solve(&r).unwrap();
    let pi = solver.policy().to_vec();
    let mut p = vec![0.0; mdp.policy_pattern().1.len()];
    fill_policy_matrix(mdp, &pi, &mut p);
    // Infinite horizon: mass 1/(1 - gamma), the dense solve, and the series fallback.
    let dense = dense_visitation(mdp, &pi);
    let mass = 1.0 / (1.0 - gamma);
    for (name, got) in [
        ("banded", visitation_infinite(mdp, &p, mdp.start())),
        ("series", visitation_series(mdp, &p, mdp.start())),
    ] {
        let total: f64 = got.iter().sum();
        assert!(
            (total - mass).abs() < 1e-10 * mass,
            "{case} {name}: mass {total}"
        );
        for (x, y) in got.iter().zip(&dense) {
            assert!((x - y).abs() < 1e-10 * mass, "{case} {name}: {x} vs {y}");
        }
    }
    // Finite horizon, forward and backward.
    let h = 7;
    let fin = visitation_finite(mdp, &p, &[mdp.start()], h).remove(0);
    let total: f64 = fin.iter().sum();
    let want_mass = (1.0 - gamma.powi(h as i32)) / (1.0 - gamma);
    assert!(
        (total - want_mass).abs() < 1e-12 * mass,
        "{case}: finite mass {total}"
    );
    for (x, y) in fin.iter().zip(&dense_visitation_finite(mdp, &pi, h)) {
        assert!((x - y).abs() < 1e-12 * mass, "{case}: finite {x} vs {y}");
    }
    let mu = feature_expectation(mdp, &pi, mdp.start(), Horizon::Finite(h));
    let each = features_from_each_start(mdp, &pi, &p, h);
    for k in 0..d {
        let mixed: f64 = (0..n).map(|s| mdp.start()[s] * each[s * d + k]).sum();
        assert!(
            (mixed - mu[k]).abs() < 1e-11 * mass,
            "{case}: backward {mixed} vs {}",
            mu[k]
        );
    }
    let mu_inf = feature_expectation(mdp, &pi, mdp.start(), Horizon::Infinite);
    for k in 0..d {
        let want: f64 = (0..n)
            .map(|s| {
                (0..a)
                    .map(|b| dense[s] * pi[s * a + b] * mdp.features()[[s, b, k]])
                    .sum::<f64>()
            })
            .sum();
        assert!(
            (mu_inf[k] - want).abs() < 1e-10 * mass,
            "{case}: mu {} vs {want}",
            mu_inf[k]
        );
    }
    // The expert's hard value iteration runs on every shape too.
    optimal_policy(mdp, &r, params(SoftMethod::Newton)).unwrap_or_else(|e| panic!("{case}: {e}"));
}

#[test]
fn one_state_mdp_solves() {
    check_shape(Shape::OneState);
    // The band of a one-state MDP: both bandwidths zero.
    let mdp = shaped_mdp(Shape::OneState, 1, 1, 3, 2, 0.9);
    let (row_start, cols) = mdp.policy_pattern();
    let ordering = BandOrdering::for_pattern(1, row_start, cols);
    assert_eq!(ordering.bandwidths(), (0, 0));
}

#[test]
fn self_loops_only_solve() {
    check_shape(Shape::SelfLoops);
}

#[test]
fn chain_up_and_down_solve() {
    for shape in [Shape::ChainUp, Shape::ChainDown, Shape::ChainBoth] {
        check_shape(shape);
    }
    // The one-way chains have a zero bandwidth on one side (in whichever order is chosen).
    for shape in [Shape::ChainUp, Shape::ChainDown] {
        let mdp = shaped_mdp(shape, 1, 3, 2, 2, 0.9);
        let (row_start, cols) = mdp.policy_pattern();
        let (kl, ku) = BandOrdering::for_pattern(3, row_start, cols).bandwidths();
        assert_eq!(kl.min(ku), 0, "{shape:?}: ({kl}, {ku})");
    }
}

#[test]
fn dag_mdps_solve() {
    check_shape(Shape::DagUp);
    check_shape(Shape::DagDown);
}

#[test]
fn one_action_mdps_solve() {
    check_shape(Shape::OneAction);
}

#[test]
fn dense_mdps_solve() {
    check_shape(Shape::Dense);
}

#[test]
fn random_mdps_of_every_size_solve() {
    check_shape(Shape::Random);
}
