//! Shared test helpers: random small MDPs for property tests and a dense solver.

use ilirl_core::mdp::{Mdp, MdpBuilder};
use ndarray::Array3;
use rand::Rng;

/// A random MDP (`ilirl_core::mdp::random`), valid by construction.
pub fn random_mdp(seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> ilirl_core::mdp::Mdp {
    ilirl_core::mdp::random::random_mdp(seed, n, a, d, gamma).unwrap()
}

pub fn random_weights(seed: u64, d: usize) -> Vec<f64> {
    let mut rng = ilirl_core::seed::stream(seed, "test-w", 0);
    (0..d).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

/// Dense Gaussian elimination with partial pivoting (independent of the crate's band solver).
pub fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap();
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

/// The shapes of MDP the property tests cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// One state whose actions all stay.
    OneState,
    /// Every action stays where it is (P_pi diagonal: both bandwidths zero).
    SelfLoops,
    /// Moves only to the next state up (or stays): zero lower bandwidth.
    ChainUp,
    /// Moves only to the state below (or stays): zero upper bandwidth.
    ChainDown,
    /// Up, down and stay as three actions.
    ChainBoth,
    /// Successors at or above the state (upper triangular P).
    DagUp,
    /// Successors at or below the state (lower triangular P).
    DagDown,
    /// Random successors, one action.
    OneAction,
    /// Every pair reaches every state.
    Dense,
    /// [`random_mdp`].
    Random,
}

/// A random MDP of `shape` with `n` states (1 for [`Shape::OneState`]) and up to `a` actions
/// (3 for [`Shape::ChainBoth`], 1 for [`Shape::OneAction`]). Odd seeds make the chains and
/// self-loops deterministic, even ones stochastic; action 0 is always available, the others
/// with probability 0.7; features in [-1, 1]; the start random, one-hot for seeds divisible
/// by 3.
pub fn shaped_mdp(shape: Shape, seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> Mdp {
    if matches!(shape, Shape::Random | Shape::OneAction) {
        let a = if shape == Shape::OneAction { 1 } else { a };
        return random_mdp(seed, n, a, d, gamma);
    }
    let n = if shape == Shape::OneState { 1 } else { n };
    let a = if shape == Shape::ChainBoth { 3 } else { a };
    let mut rng = ilirl_core::seed::stream(seed, "shaped-mdp", shape as u64);
    let deterministic = seed % 2 == 1;
    let features = Array3::from_shape_fn((n, a, d), |_| rng.gen_range(-1.0..1.0));
    let mut transitions = Vec::new();
    for s in 0..n {
        for b in 0..a {
            if b > 0 && rng.r#gen::<f64>() < 0.3 {
                continue;
            }
            let up = (s + 1).min(n - 1);
            let down = s.saturating_sub(1);
            let targets: Vec<usize> = match shape {
                Shape::OneState | Shape::SelfLoops => vec![s],
                Shape::ChainUp => vec![up, s],
                Shape::ChainDown => vec![down, s],
                Shape::ChainBoth => vec![[up, down, s][b], s],
                Shape::DagUp => (0..rng.gen_range(1..=3))
                    .map(|_| rng.gen_range(s..n))
                    .collect(),
                Shape::DagDown => (0..rng.gen_range(1..=3))
                    .map(|_| rng.gen_range(0..=s))
                    .collect(),
                Shape::Dense => (0..n).collect(),
                Shape::OneAction | Shape::Random => unreachable!("built above"),
            };
            let targets = if deterministic && !matches!(shape, Shape::Dense) {
                vec![targets[0]]
            } else {
                targets
            };
            let mut w: Vec<f64> = targets.iter().map(|_| rng.gen_range(0.1..1.0)).collect();
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= total);
            for (t, p) in targets.into_iter().zip(w) {
                transitions.push((s, b, t, p));
            }
        }
    }
    let mut start: Vec<f64> = if seed.is_multiple_of(3) {
        let mut one_hot = vec![0.0; n];
        one_hot[rng.gen_range(0..n)] = 1.0;
        one_hot
    } else {
        (0..n).map(|_| rng.gen_range(0.0..1.0)).collect()
    };
    let total: f64 = start.iter().sum();
    start.iter_mut().for_each(|x| *x /= total);
    MdpBuilder {
        n_states: n,
        n_actions: a,
        gamma,
        features,
        transitions,
        start,
    }
    .build()
    .expect("valid shaped MDP")
}

/// P_pi as a dense `[S][S]` matrix.
pub fn dense_policy_matrix(mdp: &Mdp, policy: &[f64]) -> Vec<Vec<f64>> {
    let (n, a) = (mdp.n_states(), mdp.n_actions());
    let mut p = vec![vec![0.0; n]; n];
    for s in 0..n {
        for b in mdp.available_actions(s) {
            for (t, q) in mdp.transitions(s, b) {
                p[s][t] += policy[s * a + b] * q;
            }
        }
    }
    p
}

/// The soft value and policy by soft policy iteration with dense solves, independent of the
/// crate's solver: evaluate pi exactly, V = (I - gamma P_pi)^-1 (r_pi + H_pi), then
/// pi(a|s) = exp(Q(s, a) - logsumexp_a Q(s, a)), until V stops changing. Uses std's exp/ln.
pub fn dense_soft_solve(mdp: &Mdp, reward: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (n, a, gamma) = (mdp.n_states(), mdp.n_actions(), mdp.gamma());
    let mut policy = vec![0.0; n * a];
    for s in 0..n {
        let k = mdp.available_actions(s).count() as f64;
        for b in mdp.available_actions(s) {
            policy[s * a + b] = 1.0 / k;
        }
    }
    let mut v = vec![0.0; n];
    for _ in 0..200 {
        let p = dense_policy_matrix(mdp, &policy);
        let mut m = vec![vec![0.0; n]; n];
        let mut rhs = vec![0.0; n];
        for s in 0..n {
            m[s][s] = 1.0;
            for t in 0..n {
                m[s][t] -= gamma * p[s][t];
            }
            for b in mdp.available_actions(s) {
                let pi = policy[s * a + b];
                if pi > 0.0 {
                    rhs[s] += pi * (reward[s * a + b] - pi.ln());
                }
            }
        }
        let next_v = dense_solve(m, rhs);
        let change = next_v
            .iter()
            .zip(&v)
            .fold(0.0f64, |c, (x, y)| c.max((x - y).abs()));
        v = next_v;
        for s in 0..n {
            let q: Vec<(usize, f64)> = mdp
                .available_actions(s)
                .map(|b| {
                    let ev: f64 = mdp.transitions(s, b).map(|(t, p)| p * v[t]).sum();
                    (b, reward[s * a + b] + gamma * ev)
                })
                .collect();
            let max = q.iter().fold(f64::NEG_INFINITY, |m, &(_, x)| m.max(x));
            let lse = max + q.iter().map(|&(_, x)| (x - max).exp()).sum::<f64>().ln();
            for (b, x) in q {
                policy[s * a + b] = (x - lse).exp();
            }
        }
        if change <= 1e-13 * (1.0 + v.iter().fold(0.0f64, |m, x| m.max(x.abs()))) {
            break;
        }
    }
    (v, policy)
}

/// The infinite-horizon visitation (I - gamma P_pi^T)^-1 P0, dense.
pub fn dense_visitation(mdp: &Mdp, policy: &[f64]) -> Vec<f64> {
    let n = mdp.n_states();
    let p = dense_policy_matrix(mdp, policy);
    let mut m = vec![vec![0.0; n]; n];
    for s in 0..n {
        m[s][s] = 1.0;
        for t in 0..n {
            m[t][s] -= mdp.gamma() * p[s][t];
        }
    }
    dense_solve(m, mdp.start().to_vec())
}

/// The finite-horizon visitation sum_{t<H} gamma^t (P_pi^T)^t P0, dense.
pub fn dense_visitation_finite(mdp: &Mdp, policy: &[f64], h: usize) -> Vec<f64> {
    let n = mdp.n_states();
    let p = dense_policy_matrix(mdp, policy);
    let mut d = mdp.start().to_vec();
    let mut acc = vec![0.0; n];
    let mut g = 1.0;
    for _ in 0..h {
        for s in 0..n {
            acc[s] += g * d[s];
        }
        let mut next = vec![0.0; n];
        for s in 0..n {
            for t in 0..n {
                next[t] += d[s] * p[s][t];
            }
        }
        d = next;
        g *= mdp.gamma();
    }
    acc
}
