//! Soft value iteration (the paper's Appendix A) and hard value iteration for the expert.
//!
//! The soft Bellman operator is B(V)(s) = log sum_a exp(r(s,a) + gamma sum_s' T(s'|s,a) V(s'))
//! over available actions, evaluated in log space (max subtracted before `exp`). Its fixed point
//! V_w gives the MaxEnt policy pi_w(a|s) = exp(Q(s,a) - V(s)).
//!
//! Two ways to the same fixed point:
//! - [`SoftMethod::Sweeps`]: Appendix A as written, V <- B(V) until it settles. Contracts by
//!   gamma per sweep: ~200 sweeps from cold at gamma = 0.9 and tolerance 1e-9.
//! - [`SoftMethod::Newton`] (default): Newton's method on B(V) - V = 0, which is soft policy
//!   iteration: each step evaluates the current soft policy exactly by a banded sparse solve of
//!   (I - gamma P_pi) dV = B(V) - V. Near the solution the factorisation of an earlier policy is
//!   reused (a chord step) and refreshed only when the residual stops shrinking fast, so a
//!   warm-started solve after a small change of w costs a few Bellman evaluations and
//!   triangular solves.
//!
//! Both stop when ||B(V) - V||_inf <= tol * (1 - gamma), which bounds the value error by `tol`
//! and the error of log pi by about 2 * tol.

use super::IrlError;
use super::band::{BandLu, BandOrdering};
use super::fastmath::{exp_nonpositive_slice, ln_positive};
use crate::mdp::Mdp;

/// A chord step that shrinks the residual by less than this factor triggers a fresh
/// factorisation (a full Newton step) at the next iteration.
const REFACTOR_RATIO: f64 = 0.01;

/// Which iteration reaches the soft fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SoftMethod {
    #[default]
    Newton,
    Sweeps,
}

/// Unchecked soft value iteration parameters; [`SoftViParams::check`] validates them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftViParams {
    /// Bound on the error of the value function, default 1e-9.
    pub tol: f64,
    /// Cap on iterations (Newton steps or sweeps), default 10_000.
    pub max_iter: usize,
    pub method: SoftMethod,
}

impl Default for SoftViParams {
    fn default() -> Self {
        SoftViParams {
            tol: 1e-9,
            max_iter: 10_000,
            method: SoftMethod::Newton,
        }
    }
}

/// Validated soft value iteration parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftVi {
    tol: f64,
    max_iter: usize,
    method: SoftMethod,
}

impl SoftViParams {
    pub fn check(self) -> Result<SoftVi, IrlError> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            return Err(IrlError::Parameter {
                name: "tol",
                value: self.tol,
                expected: "a finite number > 0",
            });
        }
        if self.max_iter == 0 {
            return Err(IrlError::Parameter {
                name: "max_iter",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(SoftVi {
            tol: self.tol,
            max_iter: self.max_iter,
            method: self.method,
        })
    }
}

impl SoftVi {
    pub fn tol(&self) -> f64 {
        self.tol
    }
}

/// Work counters of the last solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Bellman evaluations (each costs one `exp` per available pair).
    pub bellman_evaluations: usize,
    /// Banded LU factorisations.
    pub factorisations: usize,
}

/// A warm-startable soft value iteration solver for one MDP. Each [`SoftSolver::solve`] starts
/// from the previous solution.
#[derive(Debug, Clone)]
pub struct SoftSolver<'m> {
    mdp: &'m Mdp,
    params: SoftVi,
    v: Vec<f64>,
    q: Vec<f64>,
    next_v: Vec<f64>,
    policy: Vec<f64>,
    p_values: Vec<f64>,
    lu: Option<BandLu>,
    ordering: Option<BandOrdering>,
    has_factor: bool,
    residual: Vec<f64>,
    scratch: Vec<f64>,
    /// Q - max_a Q, the arguments of the exps.
    shifted: Vec<f64>,
    /// Work of every solve since construction.
    totals: SolveStats,
    /// 1 on available pairs, 0 elsewhere.
    mask: Vec<f64>,
    /// sum_a exp(Q - max Q) per state.
    sums: Vec<f64>,
    /// For MDPs whose every available pair moves to one state with certainty: that state per
    /// pair (0 where unavailable), for a faster Bellman evaluation.
    single_next: Option<Vec<usize>>,
    stats: SolveStats,
}

impl<'m> SoftSolver<'m> {
    pub fn new(mdp: &'m Mdp, params: SoftVi) -> Self {
        let (n, a) = (mdp.n_states(), mdp.n_actions());
        let nnz = mdp.policy_pattern().1.len();
        SoftSolver {
            mdp,
            params,
            v: vec![0.0; n],
            q: vec![0.0; n * a],
            next_v: vec![0.0; n],
            policy: vec![0.0; n * a],
            p_values: vec![0.0; nnz],
            lu: None,
            ordering: None,
            has_factor: false,
            residual: vec![0.0; n],
            scratch: Vec::with_capacity(n),
            shifted: vec![0.0; n * a],
            totals: SolveStats::default(),
            sums: vec![0.0; n],
            single_next: deterministic_next(mdp),
            mask: (0..n * a)
                .map(|i| {
                    if mdp.is_available(i / a, i % a) {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect(),
            stats: SolveStats::default(),
        }
    }

    /// Forget the warm start (the next solve starts from V = 0).
    pub fn reset(&mut self) {
        self.v.fill(0.0);
        self.has_factor = false;
    }

    /// Solve for the reward table `reward[s * A + a]` (see [`Mdp::reward`]).
    pub fn solve(&mut self, reward: &[f64]) -> Result<(), IrlError> {
        assert_eq!(reward.len(), self.q.len(), "reward table must be [S * A]");
        self.stats = SolveStats::default();
        let out = match self.params.method {
            SoftMethod::Sweeps => self.solve_sweeps(reward),
            SoftMethod::Newton => self.solve_newton(reward),
        };
        self.totals.bellman_evaluations += self.stats.bellman_evaluations;
        self.totals.factorisations += self.stats.factorisations;
        out
    }

    fn solve_sweeps(&mut self, reward: &[f64]) -> Result<(), IrlError> {
        let stop = self.params.tol * (1.0 - self.mdp.gamma());
        let mut last = f64::INFINITY;
        for _ in 0..self.params.max_iter {
            let res = self.bellman(reward);
            std::mem::swap(&mut self.v, &mut self.next_v);
            last = res;
            if res <= stop {
                return Ok(());
            }
        }
        Err(IrlError::NotConverged {
            iterations: self.params.max_iter,
            residual: last,
            tol: stop,
        })
    }

    fn solve_newton(&mut self, reward: &[f64]) -> Result<(), IrlError> {
        let gamma = self.mdp.gamma();
        let stop = self.params.tol * (1.0 - gamma);
        let mut previous = f64::INFINITY;
        let mut last = f64::INFINITY;
        for _ in 0..self.params.max_iter {
            let res = self.bellman(reward);
            last = res;
            if !res.is_finite() {
                return Err(IrlError::NotFinite { what: "soft value" });
            }
            if res <= stop {
                // One last Bellman step: V = B(V), and the policy is softmax Q(V), consistent.
                std::mem::swap(&mut self.v, &mut self.next_v);
                return Ok(());
            }
            if !self.has_factor || res > REFACTOR_RATIO * previous {
                self.factor_current_policy();
            }
            for (r, (b, v)) in self
                .residual
                .iter_mut()
                .zip(self.next_v.iter().zip(&self.v))
            {
                *r = b - v;
            }
            let lu = self.lu.as_ref().expect("factored above");
            lu.solve(&mut self.residual, &mut self.scratch);
            for (v, d) in self.v.iter_mut().zip(&self.residual) {
                *v += d;
            }
            previous = res;
        }
        Err(IrlError::NotConverged {
            iterations: self.params.max_iter,
            residual: last,
            tol: stop,
        })
    }

    /// Q = r + gamma T V, next_v = B(V), policy = softmax Q; returns ||B(V) - V||_inf.
    /// Three passes so that the `exp`s run over one contiguous slice (vectorised).
    fn bellman(&mut self, reward: &[f64]) -> f64 {
        self.stats.bellman_evaluations += 1;
        let mdp = self.mdp;
        let gamma = mdp.gamma();
        let n_a = mdp.n_actions();
        let (next, prob, _) = mdp.transition_arrays();
        if let Some(single) = &self.single_next {
            // Deterministic moves: Q = r + gamma V(next), -inf where unavailable.
            for (((q, &r), &n), &m) in self.q.iter_mut().zip(reward).zip(single).zip(&self.mask) {
                *q = if m > 0.0 {
                    r + gamma * self.v[n]
                } else {
                    f64::NEG_INFINITY
                };
            }
        } else {
            for s in 0..mdp.n_states() {
                for a in 0..n_a {
                    let i = s * n_a + a;
                    let r = mdp.row_range(s, a);
                    if r.is_empty() {
                        self.q[i] = f64::NEG_INFINITY;
                        continue;
                    }
                    let mut ev = 0.0;
                    for e in r {
                        ev += prob[e] * self.v[next[e]];
                    }
                    self.q[i] = reward[i] + gamma * ev;
                }
            }
        }
        for ((row, shifted), nv) in self
            .q
            .chunks_exact(n_a)
            .zip(self.shifted.chunks_exact_mut(n_a))
            .zip(self.next_v.iter_mut())
        {
            let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            *nv = best;
            for (z, &q) in shifted.iter_mut().zip(row) {
                *z = q - best;
            }
        }
        exp_nonpositive_slice(&self.shifted, &mut self.policy);
        for s in 0..mdp.n_states() {
            let row = &mut self.policy[s * n_a..(s + 1) * n_a];
            let mask = &self.mask[s * n_a..(s + 1) * n_a];
            let sum: f64 = row.iter().zip(mask).map(|(p, m)| p * m).sum();
            let inv = 1.0 / sum;
            for (p, m) in row.iter_mut().zip(mask) {
                *p *= m * inv;
            }
            self.sums[s] = sum;
        }
        let mut res: f64 = 0.0;
        for ((nv, &sum), &v) in self.next_v.iter_mut().zip(&self.sums).zip(&self.v) {
            *nv += ln_positive(sum);
            res = res.max((*nv - v).abs());
        }
        res
    }

    fn factor_current_policy(&mut self) {
        self.stats.factorisations += 1;
        let mdp = self.mdp;
        let (row_start, cols) = mdp.policy_pattern();
        fill_policy_matrix(mdp, &self.policy, &mut self.p_values);
        if self.ordering.is_none() {
            self.ordering = Some(BandOrdering::for_pattern(mdp.n_states(), row_start, cols));
        }
        let ordering = self.ordering.as_ref().expect("set above");
        let lu = self.lu.get_or_insert_with(|| BandLu::new(ordering));
        lu.factor_i_minus_gamma_p(mdp.gamma(), row_start, cols, &self.p_values);
        self.has_factor = true;
    }

    /// V of the last solve.
    pub fn value(&self) -> &[f64] {
        &self.v
    }
    /// pi(a|s) of the last solve, `[S * A]`, zero on unavailable pairs.
    pub fn policy(&self) -> &[f64] {
        &self.policy
    }
    /// Q(s, a) of the last solve, `[S * A]`, -inf on unavailable pairs.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// log pi(a|s) of the last solve, -inf on unavailable pairs.
    pub fn log_policy(&self) -> Vec<f64> {
        let n_a = self.mdp.n_actions();
        self.q
            .iter()
            .enumerate()
            .map(|(i, &q)| {
                if q == f64::NEG_INFINITY {
                    q
                } else {
                    q - self.v[i / n_a]
                }
            })
            .collect()
    }
    pub fn stats(&self) -> SolveStats {
        self.stats
    }
    /// Work of every solve since the solver was made.
    pub fn totals(&self) -> SolveStats {
        self.totals
    }
}

fn deterministic_next(mdp: &Mdp) -> Option<Vec<usize>> {
    let (next, _, _) = mdp.transition_arrays();
    let mut out = vec![0; mdp.n_states() * mdp.n_actions()];
    for s in 0..mdp.n_states() {
        for a in 0..mdp.n_actions() {
            let r = mdp.row_range(s, a);
            match r.len() {
                0 => {}
                1 => out[s * mdp.n_actions() + a] = next[r.start],
                _ => return None,
            }
        }
    }
    Some(out)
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
pub fn optimal_policy(
    mdp: &Mdp,
    reward: &[f64],
    params: SoftVi,
) -> Result<DeterministicPolicy, IrlError> {
    let gamma = mdp.gamma();
    let (n, n_a) = (mdp.n_states(), mdp.n_actions());
    let stop = params.tol * (1.0 - gamma);
    let mut v = vec![0.0; n];
    let mut q = vec![f64::NEG_INFINITY; n * n_a];
    let mut converged = false;
    let mut last = f64::INFINITY;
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
