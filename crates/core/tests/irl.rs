use ilirl_core::irl::occupancy::{
    Horizon, feature_expectation, feature_expectation_mc, features_from_each_start, mean_features,
    visitation_finite, visitation_infinite,
};
use ilirl_core::irl::sample::sample_trajectory;
use ilirl_core::irl::soft_vi::fill_policy_matrix;
use ilirl_core::irl::{SoftMethod, SoftSolver, SoftViParams, optimal_policy};
use ilirl_core::mdp::{grid, hanoi};

use crate::common::{dense_solve, random_mdp, random_weights};

fn params(tol: f64, method: SoftMethod) -> ilirl_core::irl::SoftVi {
    SoftViParams {
        tol,
        max_iter: 100_000,
        method,
    }
    .check()
    .unwrap()
}

#[test]
fn soft_policies_are_distributions_and_both_methods_agree() {
    for seed in 0..40 {
        let (n, a, d) = (
            3 + (seed as usize % 9),
            1 + (seed as usize % 4),
            1 + (seed as usize % 5),
        );
        let gamma = [0.5, 0.9, 0.95][seed as usize % 3];
        let mdp = random_mdp(seed, n, a, d, gamma);
        let w: Vec<f64> = random_weights(seed, d).iter().map(|x| x * 3.0).collect();
        let r = mdp.reward(&w);
        let mut newton = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Newton));
        newton.solve(&r).unwrap();
        let mut sweeps = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Sweeps));
        sweeps.solve(&r).unwrap();
        for s in 0..n {
            let row = &newton.policy()[s * a..(s + 1) * a];
            let total: f64 = row.iter().sum();
            assert!(
                (total - 1.0).abs() < 1e-12,
                "seed {seed}: row {s} sums to {total}"
            );
            for b in 0..a {
                if !mdp.is_available(s, b) {
                    assert_eq!(row[b], 0.0);
                }
            }
            assert!((newton.value()[s] - sweeps.value()[s]).abs() < 1e-10);
            // The soft Bellman equation holds, computed here independently.
            let mut terms = Vec::new();
            for b in mdp.available_actions(s) {
                let ev: f64 = mdp
                    .transitions(s, b)
                    .map(|(t, p)| p * newton.value()[t])
                    .sum();
                terms.push(r[s * a + b] + gamma * ev);
            }
            let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let v = m + terms.iter().map(|q| (q - m).exp()).sum::<f64>().ln();
            assert!(
                (v - newton.value()[s]).abs() < 1e-10,
                "seed {seed}: Bellman residual at {s}"
            );
        }
        for (p, q) in newton.policy().iter().zip(sweeps.policy()) {
            assert!((p - q).abs() < 1e-10);
        }
    }
}

/// Each way the solver evaluates E V(s') (by diagonal on the grids, deterministic or not, one
/// next state per pair on Hanoi) satisfies the soft Bellman equation, computed independently,
/// before and after a warm solve's first-order start.
#[test]
fn every_transition_layout_satisfies_the_soft_bellman_equation() {
    let grid = grid::gridworld().unwrap();
    for mdp in [
        grid.clone(),
        grid.with_slip(0.3).unwrap(),
        hanoi::hanoi().unwrap(),
    ] {
        let (a, d) = (mdp.n_actions(), mdp.n_features());
        let mut solver = SoftSolver::new(&mdp, params(1e-11, SoftMethod::Newton));
        for seed in 0..3 {
            let w = random_weights(40 + seed, d);
            let r = mdp.reward(&w);
            solver.solve_weights(&w).unwrap();
            for s in 0..mdp.n_states() {
                let terms: Vec<f64> = mdp
                    .available_actions(s)
                    .map(|b| {
                        let ev: f64 = mdp
                            .transitions(s, b)
                            .map(|(t, p)| p * solver.value()[t])
                            .sum();
                        r[s * a + b] + mdp.gamma() * ev
                    })
                    .collect();
                let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let v = m + terms.iter().map(|q| (q - m).exp()).sum::<f64>().ln();
                assert!(
                    (v - solver.value()[s]).abs() < 1e-9,
                    "state {s}: {v} vs {}",
                    solver.value()[s]
                );
                let row = &solver.policy()[s * a..(s + 1) * a];
                for (b, q) in mdp.available_actions(s).zip(&terms) {
                    assert!((row[b] - (q - v).exp()).abs() < 1e-9);
                }
            }
        }
    }
}

#[test]
fn warm_started_solves_match_cold_ones() {
    let mdp = random_mdp(3, 30, 4, 5, 0.9);
    let mut warm = SoftSolver::new(&mdp, params(1e-11, SoftMethod::Newton));
    let mut w = random_weights(3, 5);
    for t in 1..30 {
        w.iter_mut()
            .enumerate()
            .for_each(|(k, x)| *x += ((k + t) as f64).sin() / t as f64);
        let r = mdp.reward(&w);
        warm.solve(&r).unwrap();
        let mut cold = SoftSolver::new(&mdp, params(1e-11, SoftMethod::Sweeps));
        cold.solve(&r).unwrap();
        for (x, y) in warm.value().iter().zip(cold.value()) {
            assert!((x - y).abs() < 1e-9, "step {t}: {x} vs {y}");
        }
    }
}

#[test]
fn not_converging_is_an_error() {
    let mdp = random_mdp(1, 10, 3, 2, 0.99);
    let mut s = SoftSolver::new(
        &mdp,
        SoftViParams {
            tol: 1e-12,
            max_iter: 3,
            method: SoftMethod::Sweeps,
        }
        .check()
        .unwrap(),
    );
    let err = s.solve(&mdp.reward(&[1.0, -1.0])).unwrap_err();
    assert!(err.to_string().contains("did not converge"), "{err}");
    assert!(
        SoftViParams {
            tol: -1.0,
            ..Default::default()
        }
        .check()
        .is_err()
    );
}

#[test]
fn occupancy_mass_is_discounted_horizon() {
    for seed in 0..20 {
        let gamma = 0.9;
        let mdp = random_mdp(100 + seed, 12, 3, 2, gamma);
        let mut solver = SoftSolver::new(&mdp, params(1e-10, SoftMethod::Newton));
        solver.solve(&mdp.reward(&random_weights(seed, 2))).unwrap();
        let mut p = vec![0.0; mdp.policy_pattern().1.len()];
        fill_policy_matrix(&mdp, solver.policy(), &mut p);
        let inf: f64 = visitation_infinite(&mdp, &p, mdp.start()).iter().sum();
        assert!((inf - 1.0 / (1.0 - gamma)).abs() < 1e-10, "{inf}");
        let h = 7;
        let fin: f64 = visitation_finite(&mdp, &p, &[mdp.start()], h)[0]
            .iter()
            .sum();
        assert!(
            (fin - (1.0 - gamma.powi(h as i32)) / (1.0 - gamma)).abs() < 1e-12,
            "{fin}"
        );
    }
}

/// The gridworld's visitation runs diagonal by diagonal; it matches a dense propagation, with
/// and without random transitions.
#[test]
fn diagonal_visitation_matches_dense_propagation() {
    let base = grid::gridworld().unwrap();
    for mdp in [base.clone(), base.with_slip(0.2).unwrap()] {
        let diagonals = mdp.policy_diagonals().expect("a grid lies on 5 diagonals");
        assert_eq!(diagonals.offsets, vec![-20, -1, 0, 1, 20]);
        let n = mdp.n_states();
        let mut solver = SoftSolver::new(&mdp, params(1e-10, SoftMethod::Newton));
        solver
            .solve(&mdp.reward(&random_weights(3, mdp.n_features())))
            .unwrap();
        let pi = solver.policy();
        let mut p = vec![0.0; mdp.policy_pattern().1.len()];
        fill_policy_matrix(&mdp, pi, &mut p);
        // The solver's own P_pi, by diagonal, is the same matrix.
        let mut by_diagonal = vec![f64::NAN; p.len()];
        solver.policy_matrix(&mut by_diagonal);
        for (x, y) in by_diagonal.iter().zip(&p) {
            assert!((x - y).abs() < 1e-15, "{x} vs {y}");
        }
        let mut one_hot = vec![0.0; n];
        one_hot[57] = 1.0;
        let h = 40;
        let got = visitation_finite(&mdp, &p, &[mdp.start(), &one_hot], h);
        let a = mdp.n_actions();
        for (start, got) in [mdp.start(), &one_hot[..]].into_iter().zip(&got) {
            let mut d = start.to_vec();
            let mut want = vec![0.0; n];
            let mut g = 1.0;
            for _ in 0..h {
                let mut next = vec![0.0; n];
                for s in 0..n {
                    want[s] += g * d[s];
                    for b in mdp.available_actions(s) {
                        for (t, q) in mdp.transitions(s, b) {
                            next[t] += d[s] * pi[s * a + b] * q;
                        }
                    }
                }
                d = next;
                g *= mdp.gamma();
            }
            for (x, y) in got.iter().zip(&want) {
                assert!((x - y).abs() < 1e-12, "{x} vs {y}");
            }
        }
    }
    // Hanoi's moves are not on few diagonals: the general path.
    assert!(hanoi::hanoi().unwrap().policy_diagonals().is_none());
}

#[test]
fn infinite_horizon_feature_expectation_matches_a_dense_solve() {
    let mdp = random_mdp(7, 15, 3, 4, 0.8);
    let (n, a, d) = (15, 3, 4);
    let mut solver = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Newton));
    solver.solve(&mdp.reward(&random_weights(7, d))).unwrap();
    let pi = solver.policy();
    // (I - gamma P^T) D = P0, dense.
    let mut m = vec![vec![0.0; n]; n];
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for s in 0..n {
        for b in mdp.available_actions(s) {
            for (t, p) in mdp.transitions(s, b) {
                m[t][s] -= 0.8 * pi[s * a + b] * p;
            }
        }
    }
    let dvis = dense_solve(m, mdp.start().to_vec());
    let mut expected = vec![0.0; d];
    for s in 0..n {
        for b in 0..a {
            for k in 0..d {
                expected[k] += dvis[s] * pi[s * a + b] * mdp.features()[[s, b, k]];
            }
        }
    }
    let got = feature_expectation(&mdp, pi, mdp.start(), Horizon::Infinite);
    for (x, y) in got.iter().zip(&expected) {
        assert!((x - y).abs() < 1e-10, "{x} vs {y}");
    }
}

#[test]
fn finite_horizon_feature_expectation_matches_enumeration() {
    let mdp = random_mdp(11, 4, 2, 3, 0.7);
    let (a, d, h) = (2, 3, 4);
    let mut solver = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Newton));
    solver.solve(&mdp.reward(&random_weights(11, d))).unwrap();
    let pi = solver.policy().to_vec();
    // Sum over every (s_0, a_0, ..., s_{H-1}, a_{H-1}) path by recursion.
    fn walk(
        mdp: &ilirl_core::mdp::Mdp,
        pi: &[f64],
        s: usize,
        t: usize,
        h: usize,
        prob: f64,
        out: &mut [f64],
    ) {
        if t == h {
            return;
        }
        let a = mdp.n_actions();
        for b in mdp.available_actions(s) {
            let pb = prob * pi[s * a + b];
            for k in 0..out.len() {
                out[k] += pb * 0.7f64.powi(t as i32) * mdp.features()[[s, b, k]];
            }
            for (next, p) in mdp.transitions(s, b) {
                walk(mdp, pi, next, t + 1, h, pb * p, out);
            }
        }
    }
    let mut expected = vec![0.0; d];
    for s in 0..4 {
        walk(&mdp, &pi, s, 0, h, mdp.start()[s], &mut expected);
    }
    let got = feature_expectation(&mdp, &pi, mdp.start(), Horizon::Finite(h));
    for (x, y) in got.iter().zip(&expected) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    // The backward recursion from every start agrees with forward propagation.
    let mut p = vec![0.0; mdp.policy_pattern().1.len()];
    fill_policy_matrix(&mdp, &pi, &mut p);
    let each = features_from_each_start(&mdp, &pi, &p, h);
    let _ = a;
    let mut mixed = vec![0.0; d];
    for s in 0..4 {
        for k in 0..d {
            mixed[k] += mdp.start()[s] * each[s * d + k];
        }
    }
    for (x, y) in mixed.iter().zip(&expected) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

#[test]
fn maxent_gradient_vanishes_for_demonstrations_of_the_learners_own_policy() {
    let mdp = random_mdp(21, 8, 3, 3, 0.9);
    let w = random_weights(21, 3);
    let mut solver = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Newton));
    solver.solve(&mdp.reward(&w)).unwrap();
    let pi = solver.policy().to_vec();
    let h = 10;
    let mut rng = ilirl_core::seed::stream(5, "grad", 0);
    let n = 40_000;
    let demos: Vec<_> = (0..n)
        .map(|_| {
            let s0 = ilirl_core::irl::sample::sample_categorical(mdp.start(), &mut rng);
            sample_trajectory(&mdp, &pi, s0, h, 0.0, &mut rng)
        })
        .collect();
    let mu_demos = mean_features(&mdp, &demos);
    let mu_pi = feature_expectation(&mdp, &pi, mdp.start(), Horizon::Finite(h));
    let grad: f64 = mu_demos
        .iter()
        .zip(&mu_pi)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    // Features are in [-1, 1] and sum_t gamma^t < 6.6: the Monte-Carlo error is ~6.6/sqrt(n).
    assert!(grad < 4.0 * 6.6 / (n as f64).sqrt(), "gradient norm {grad}");
    // Demonstrations of another policy give a clearly non-zero gradient.
    let mut other = SoftSolver::new(&mdp, params(1e-12, SoftMethod::Newton));
    other
        .solve(&mdp.reward(&w.iter().map(|x| -5.0 * x).collect::<Vec<_>>()))
        .unwrap();
    let mu_other = feature_expectation(&mdp, other.policy(), mdp.start(), Horizon::Finite(h));
    let off: f64 = mu_other
        .iter()
        .zip(&mu_pi)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(off > 10.0 * grad, "{off} vs {grad}");
    // And the Monte-Carlo estimator agrees with the exact one.
    let mc = feature_expectation_mc(&mdp, &pi, mdp.start(), Horizon::Finite(h), 20_000, &mut rng);
    let err: f64 = mc
        .iter()
        .zip(&mu_pi)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(err < 4.0 * 6.6 / (20_000f64).sqrt(), "MC error {err}");
}

#[test]
fn hanoi_optimal_solutions_have_the_known_lengths() {
    let mdp = hanoi::hanoi().unwrap();
    let soft_vi = params(1e-12, SoftMethod::Newton);
    let expert = optimal_policy(&mdp, &mdp.reward(&hanoi::true_weights()), soft_vi).unwrap();
    let goal = hanoi::goal_state();
    let steps_to_goal = |mut s: usize| {
        let mut n = 0;
        while s != goal {
            s = hanoi::apply_move(s, expert.action[s]).unwrap();
            n += 1;
            assert!(n <= 15, "no solution within 15 moves");
        }
        n
    };
    // All disks on the first rod: 2^4 - 1 = 15 moves.
    assert_eq!(steps_to_goal(hanoi::state_of(&[0; 4])), 15);
    assert_eq!(steps_to_goal(hanoi::state_of(&[1; 4])), 15);
    // Only the smallest disk misplaced: one move.
    assert_eq!(steps_to_goal(hanoi::state_of(&[0, 2, 2, 2])), 1);
    // The expert's lengths equal breadth-first distances for every state.
    let mut dist = vec![usize::MAX; 81];
    dist[goal] = 0;
    let mut frontier = vec![goal];
    while let Some(s) = frontier.first().copied() {
        frontier.remove(0);
        for a in 0..6 {
            if let Some(t) = hanoi::apply_move(s, a)
                && dist[t] == usize::MAX
            {
                dist[t] = dist[s] + 1;
                frontier.push(t);
            }
        }
    }
    for s in 0..81 {
        assert_eq!(steps_to_goal(s), dist[s], "state {s}");
    }
    assert_eq!(*dist.iter().max().unwrap(), 15);
}

#[test]
fn grid_expert_reaches_the_goal_and_stays() {
    let mdp = grid::gridworld().unwrap();
    let w = grid::GridMap::OneGoal.true_weights();
    let expert = optimal_policy(&mdp, &mdp.reward(&w), params(1e-10, SoftMethod::Newton)).unwrap();
    let map = grid::reward_map(&w);
    let best = map.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut s = grid::state_of(0, 0);
    for _ in 0..60 {
        s = grid::step(s, expert.action[s]);
    }
    let (r, c) = grid::cell_of(s);
    assert_eq!(map[[r, c]], best, "the expert settles on the best cell");
    assert_eq!(grid::step(s, expert.action[s]), s, "and stays there");
}
