//! How the soft Bellman evaluation reads an MDP's transitions (chosen once per MDP): along
//! the few diagonals P_pi's pattern lies on (the gridworlds), through one next state per pair,
//! or by gathering each row; and P_pi built from a policy the same way.

use super::simd::multiversion;
use crate::mdp::Mdp;

/// How the Bellman evaluation reads the transitions, chosen once per MDP.
#[derive(Debug, Clone)]
pub(crate) enum Layout {
    /// P_pi's pattern lies on few diagonals (the gridworlds, with or without random moves).
    ByDiagonal(DiagonalTransitions),
    /// Otherwise, when every available pair moves to one state with certainty: that state per
    /// pair (0 where unavailable), `[A * S]`.
    Single(Vec<usize>),
    /// Otherwise the rows padded to the longest.
    Padded(Ell),
}

impl Layout {
    pub(crate) fn of(mdp: &Mdp) -> Layout {
        if let Some(t) = DiagonalTransitions::new(mdp) {
            Layout::ByDiagonal(t)
        } else if let Some(single) = deterministic_next(mdp) {
            Layout::Single(single)
        } else {
            Layout::Padded(Ell::new(mdp))
        }
    }
}

/// The transitions by diagonal of P_pi's pattern, action-major: T(s + o_k | s, a) at
/// `(a * K + k) * S + s` (entries to the same next state summed, in row order). Each action
/// reads V along only the diagonals it uses: contiguous shifted slices instead of gathers.
#[derive(Debug, Clone)]
pub(crate) struct DiagonalTransitions {
    pub(crate) offsets: Vec<isize>,
    pub(crate) prob: Vec<f64>,
    /// The diagonals each action's moves use (a gridworld's deterministic move: its own and
    /// the diagonal of staying put at a wall).
    pub(crate) used: Vec<Vec<usize>>,
    pub(crate) front: usize,
    pub(crate) back: usize,
}

impl DiagonalTransitions {
    pub(crate) fn new(mdp: &Mdp) -> Option<DiagonalTransitions> {
        let diagonals = mdp.policy_diagonals()?;
        let (n, n_a) = (mdp.n_states(), mdp.n_actions());
        let k_max = diagonals.offsets.len();
        let (next, prob, _) = mdp.transition_arrays();
        let mut out = vec![0.0; n_a * k_max * n];
        for s in 0..n {
            for a in 0..n_a {
                for e in mdp.row_range(s, a) {
                    let o = next[e] as isize - s as isize;
                    let k = diagonals
                        .offsets
                        .binary_search(&o)
                        .expect("every transition is on a diagonal of the pattern");
                    out[(a * k_max + k) * n + s] += prob[e];
                }
            }
        }
        let offsets = diagonals.offsets.clone();
        let used = (0..n_a)
            .map(|a| {
                (0..k_max)
                    .filter(|&k| {
                        out[(a * k_max + k) * n..(a * k_max + k + 1) * n]
                            .iter()
                            .any(|&p| p != 0.0)
                    })
                    .collect()
            })
            .collect();
        Some(DiagonalTransitions {
            used,
            front: (-offsets.iter().copied().min().unwrap_or(0)).max(0) as usize,
            back: offsets.iter().copied().max().unwrap_or(0).max(0) as usize,
            offsets,
            prob: out,
        })
    }
}

/// The transitions as a table padded to the longest row, action-major: entry `k` of pair
/// `(s, a)` at `(a * width + k) * S + s`; padding has probability 0 (and next state `s`).
#[derive(Debug, Clone)]
pub(crate) struct Ell {
    pub(crate) width: usize,
    pub(crate) next: Vec<usize>,
    pub(crate) prob: Vec<f64>,
}

impl Ell {
    pub(crate) fn new(mdp: &Mdp) -> Ell {
        let (n, n_a) = (mdp.n_states(), mdp.n_actions());
        let width = (0..n)
            .flat_map(|s| (0..n_a).map(move |a| (s, a)))
            .map(|(s, a)| mdp.row_range(s, a).len())
            .max()
            .unwrap_or(0);
        let (next, prob, _) = mdp.transition_arrays();
        let mut ell = Ell {
            width,
            next: (0..n_a * width).flat_map(|_| 0..n).collect(),
            prob: vec![0.0; n_a * width * n],
        };
        for s in 0..n {
            for a in 0..n_a {
                for (k, e) in mdp.row_range(s, a).enumerate() {
                    let at = (a * width + k) * n + s;
                    ell.next[at] = next[e];
                    ell.prob[at] = prob[e];
                }
            }
        }
        ell
    }
}

pub(crate) fn deterministic_next(mdp: &Mdp) -> Option<Vec<usize>> {
    let (next, _, _) = mdp.transition_arrays();
    let (n, n_a) = (mdp.n_states(), mdp.n_actions());
    let mut out = vec![0; n * n_a];
    for s in 0..n {
        for a in 0..n_a {
            let r = mdp.row_range(s, a);
            match r.len() {
                0 => {}
                1 => out[a * n + s] = next[r.start],
                _ => return None,
            }
        }
    }
    Some(out)
}

multiversion! {
/// P_pi(s, s + o_k) = sum_a pi(a|s) T(s + o_k | s, a), diagonal by diagonal over the actions
/// that use it, written to the pattern slots.
pub(crate) fn policy_matrix_by_diagonal / policy_matrix_by_diagonal_with(
    t: &DiagonalTransitions,
    diagonals: &crate::mdp::Diagonals,
    policy_t: &[f64],
    n: usize,
    out: &mut [f64],
) {
    let k_max = t.offsets.len();
    let mut acc = vec![0.0; n];
    for k in 0..k_max {
        acc.fill(0.0);
        for (a, used) in t.used.iter().enumerate() {
            if !used.contains(&k) {
                continue;
            }
            let at = (a * k_max + k) * n;
            for ((x, &p), &q) in acc
                .iter_mut()
                .zip(&policy_t[a * n..(a + 1) * n])
                .zip(&t.prob[at..at + n])
            {
                *x += p * q;
            }
        }
        for (&e, &x) in diagonals.slot[k * n..(k + 1) * n].iter().zip(&acc) {
            if e != crate::mdp::Diagonals::ABSENT {
                out[e] = x;
            }
        }
    }
}
}

/// Values of P_pi(s, s') = sum_a pi(a|s) T(s'|s,a) on the MDP's policy pattern.
pub fn fill_policy_matrix(mdp: &Mdp, policy: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    let n_a = mdp.n_actions();
    let (_, prob, slot) = mdp.transition_arrays();
    for s in 0..mdp.n_states() {
        for a in 0..n_a {
            let pi = policy[s * n_a + a];
            if pi == 0.0 {
                continue;
            }
            for e in mdp.row_range(s, a) {
                out[slot[e]] += pi * prob[e];
            }
        }
    }
}
