//! Trajectory sampling from a policy, with a probability of random actions (the paper's
//! suboptimal demonstrations). Random transitions are part of the MDP itself
//! ([`crate::mdp::Mdp::with_slip`]), so exact and sampled computations see the same dynamics.

use rand::Rng;

use crate::mdp::{Mdp, Trajectory};

/// Draw an index from a probability vector (zeros are never drawn).
pub fn sample_categorical(probs: &[f64], rng: &mut impl Rng) -> usize {
    let u: f64 = rng.r#gen::<f64>() * probs.iter().sum::<f64>();
    let mut acc = 0.0;
    let mut last = 0;
    for (i, &p) in probs.iter().enumerate() {
        if p > 0.0 {
            acc += p;
            last = i;
            if u < acc {
                return i;
            }
        }
    }
    last
}

/// A trajectory of `steps` (state, action) pairs from `s0`. With probability
/// `random_action_prob` an action is drawn uniformly among the available ones instead of from
/// `policy` (`[S * A]`).
pub fn sample_trajectory(
    mdp: &Mdp,
    policy: &[f64],
    s0: usize,
    steps: usize,
    random_action_prob: f64,
    rng: &mut impl Rng,
) -> Trajectory {
    // The capacity is a hint: a long horizon grows the vector as it is walked.
    let mut out = Vec::with_capacity(steps.min(1 << 16));
    walk(mdp, policy, s0, steps, random_action_prob, rng, |s, a| {
        out.push((s, a))
    });
    Trajectory { steps: out }
}

/// Walk [`sample_trajectory`]'s path (the same draws from `rng`), handing each (state, action)
/// pair to `visit` instead of storing it.
pub fn walk(
    mdp: &Mdp,
    policy: &[f64],
    s0: usize,
    steps: usize,
    random_action_prob: f64,
    rng: &mut impl Rng,
    mut visit: impl FnMut(usize, usize),
) {
    let n_a = mdp.n_actions();
    let (next, prob, _) = mdp.transition_arrays();
    let mut s = s0;
    for _ in 0..steps {
        let a = if random_action_prob > 0.0 && rng.r#gen::<f64>() < random_action_prob {
            let avail: Vec<usize> = mdp.available_actions(s).collect();
            avail[rng.gen_range(0..avail.len())]
        } else {
            sample_categorical(&policy[s * n_a..(s + 1) * n_a], rng)
        };
        visit(s, a);
        let r = mdp.row_range(s, a);
        s = if r.len() == 1 {
            next[r.start]
        } else {
            next[r.start + sample_categorical(&prob[r], rng)]
        };
    }
}
