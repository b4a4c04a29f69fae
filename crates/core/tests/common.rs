//! Shared test helpers: random small MDPs for property tests and a dense solver.

use ilirl_core::mdp::{Mdp, MdpBuilder};
use ndarray::Array3;
use rand::Rng;

/// A random MDP: some unavailable pairs, stochastic rows, random features and start.
pub fn random_mdp(seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> Mdp {
    let mut rng = ilirl_core::seed::stream(seed, "test-mdp", 0);
    let features = Array3::from_shape_fn((n, a, d), |_| rng.gen_range(-1.0..1.0));
    let mut transitions = Vec::new();
    for s in 0..n {
        for b in 0..a {
            // Action 0 is always available; others with probability 0.7.
            if b > 0 && rng.r#gen::<f64>() < 0.3 {
                continue;
            }
            let k = rng.gen_range(1..=3.min(n));
            let mut w: Vec<f64> = (0..k).map(|_| rng.gen_range(0.1..1.0)).collect();
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= total);
            for p in w {
                transitions.push((s, b, rng.gen_range(0..n), p));
            }
        }
    }
    let mut start: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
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
    .expect("valid random MDP")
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
