//! Hard value iteration: the expert's optimal deterministic policy (ties to the lowest action
//! index), V*(s) = max_a r(s,a) + gamma sum_s' T(s'|s,a) V*(s').

use super::IrlError;
use super::soft_vi::{SoftVi, finite_max_abs, resolution};
use crate::mdp::Mdp;

/// A deterministic policy: one action per state.
#[derive(Debug, Clone, PartialEq)]
pub struct DeterministicPolicy {
    pub action: Vec<usize>,
    /// Optimal state values V*(s).
    pub value: Vec<f64>,
}

impl DeterministicPolicy {
    /// As a `[S * A]` probability table.
    pub fn to_table(&self, n_actions: usize) -> Vec<f64> {
        let mut t = vec![0.0; self.action.len() * n_actions];
        for (s, &a) in self.action.iter().enumerate() {
            t[s * n_actions + a] = 1.0;
        }
        t
    }
}

/// Hard value iteration, V(s) = max_a Q(s, a), for the expert's optimal policy. Ties (Q within
/// 1e-9 * (1 + |max|) of the best) go to the lowest action index, so the policy is reproducible.
/// Stops as the soft solve does (module docs: `tol`, or f64's resolution at ||V||); the
/// available pairs' rewards must be finite, and a value that overflows is an error.
pub fn optimal_policy(
    mdp: &Mdp,
    reward: &[f64],
    params: SoftVi,
) -> Result<DeterministicPolicy, IrlError> {
    let gamma = mdp.gamma();
    let (n, n_a) = (mdp.n_states(), mdp.n_actions());
    if reward.len() != n * n_a {
        return Err(IrlError::RewardLength {
            expected: n * n_a,
            got: reward.len(),
        });
    }
    for s in 0..n {
        for a in mdp.available_actions(s) {
            let r = reward[s * n_a + a];
            if !r.is_finite() {
                return Err(IrlError::NonFiniteResult {
                    quantity: "reward r(s, a), index s * A + a",
                    index: s * n_a + a,
                    value: r,
                });
            }
        }
    }
    let tol_stop = params.tol * (1.0 - gamma);
    let resolution = resolution(mdp);
    let mut v = vec![0.0; n];
    let mut q = vec![f64::NEG_INFINITY; n * n_a];
    let mut converged = false;
    let (mut last, mut stop) = (f64::INFINITY, tol_stop);
    for _ in 0..params.max_iter {
        let mut res: f64 = 0.0;
        let mut next_v = vec![f64::NEG_INFINITY; n];
        for s in 0..n {
            for a in mdp.available_actions(s) {
                let ev: f64 = mdp.transitions(s, a).map(|(t, p)| p * v[t]).sum();
                let x = reward[s * n_a + a] + gamma * ev;
                q[s * n_a + a] = x;
                next_v[s] = next_v[s].max(x);
            }
            res = res.max((next_v[s] - v[s]).abs());
        }
        v = next_v;
        let scale = finite_max_abs("optimal value V*(s), index s", &v)?;
        stop = tol_stop.max(resolution * scale);
        last = res;
        if res <= stop {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(IrlError::NotConverged {
            iterations: params.max_iter,
            residual: last,
            tol: stop,
        });
    }
    let action = (0..n)
        .map(|s| {
            let row = &q[s * n_a..(s + 1) * n_a];
            let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let tie = 1e-9 * (1.0 + best.abs());
            row.iter()
                .position(|&x| x >= best - tie)
                .expect("a state has an available action")
        })
        .collect();
    Ok(DeterministicPolicy { action, value: v })
}
