//! Random small MDPs (random features, some unavailable actions, stochastic rows of 1 to 3
//! successors, a random start distribution), drawn from a named stream of a seed: property
//! tests and fuzzing start from them.

use ndarray::Array3;
use rand::Rng;

use super::{Mdp, MdpBuilder, MdpError};

/// A random MDP of `n` states, `a` actions, `d` features and discount `gamma` from the stream
/// "test-mdp" of `seed`; an error only for sizes or a `gamma` no MDP can have.
pub fn random_mdp(seed: u64, n: usize, a: usize, d: usize, gamma: f64) -> Result<Mdp, MdpError> {
    if n == 0 || a == 0 {
        // No states or no actions: the builder says what is wrong.
        return MdpBuilder {
            n_states: n,
            n_actions: a,
            gamma,
            features: Array3::zeros((n, a, d)),
            transitions: Vec::new(),
            start: vec![1.0; n],
        }
        .build();
    }
    let mut rng = crate::seed::stream(seed, "test-mdp", 0);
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
}
