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
//!   triangular solves; it starts with a first-order step for the change of r, taken without
//!   a Bellman evaluation (see `SoftSolver::predict`).
//!
//! Both stop when ||B(V) - V||_inf <= max(tol * (1 - gamma), (64 + k) * eps * ||B(V)||_inf)
//! (k the longest transition row, eps = f64::EPSILON). The first term bounds the value error
//! by `tol` and the error of log pi by about 2 * tol; the second is the resolution of f64 at
//! the value's magnitude (one Bellman evaluation rounds by up to about k + 4 ulps of ||V||),
//! below which the residual is round-off: the tolerance becomes relative to ||V|| once
//! tol * (1 - gamma) falls under it (rewards of 1e6 and more), so the solve converges instead
//! of failing. Nothing changes for values small enough that tol * (1 - gamma) is resolvable.
//!
//! Newton needs a banded LU of I - gamma P_pi. Its memory and work are estimated from the
//! band before anything is allocated; when it would not fit the memory budget or would cost
//! more than the sweeps it replaces ([`BandOrdering::worth_factoring`] against
//! ln(1e-12) / ln(gamma) sweeps over the pairs and transitions), as when random successors make
//! the band as wide as the matrix, the solver runs the sweeps instead and says so in
//! [`SolveStats::method`].
//!
//! A value, policy or reward that is not finite is an error
//! ([`IrlError::NonFiniteResult`]), never an answer.

use super::IrlError;
use super::band::{BandLu, BandOrdering};
use super::fastmath::{exp_nonpositive, ln_positive};
pub use super::hard_vi::{DeterministicPolicy, optimal_policy};
use super::simd::multiversion;
pub use super::transitions::fill_policy_matrix;
use super::transitions::{Layout, policy_matrix_by_diagonal};
use crate::mdp::Mdp;

/// A chord step that shrinks the residual by less than this factor triggers a fresh
/// factorisation (a full Newton step) at the next iteration.
const REFACTOR_RATIO: f64 = 0.01;

/// The residual floor, in ulps of ||B(V)||_inf, on top of one per entry of the longest
/// transition row (see the module docs): a Bellman evaluation rounds by a few ulps, and the
/// margin keeps the floor above that noise.
const RESOLUTION_ULPS: f64 = 64.0;

/// Largest accepted `max_iter`: the sweeps need about 37 / (1 - gamma) iterations to reach
/// f64's resolution, so 10^7 covers gamma up to 1 - 4e-6; a larger cap would only let a solve
/// that cannot finish run for days.
pub const MAX_ITER_LIMIT: usize = 10_000_000;

/// Which iteration reaches the soft fixed point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SoftMethod {
    /// Soft policy iteration with banded LU solves (the plain sweeps when the band is too
    /// large; see [`SolveStats::method`]).
    #[default]
    Newton,
    /// Value iteration, V <- B(V).
    Sweeps,
}

impl SoftMethod {
    pub fn name(self) -> &'static str {
        match self {
            SoftMethod::Newton => "newton (banded LU)",
            SoftMethod::Sweeps => "sweeps",
        }
    }
}

/// Unchecked soft value iteration parameters; [`SoftViParams::check`] validates them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftViParams {
    /// Bound on the error of the value function, default 1e-9: the solve stops when
    /// ||B(V) - V||_inf <= max(tol * (1 - gamma), (64 + k) * f64::EPSILON * ||B(V)||_inf), k the
    /// longest transition row. The second term makes the tolerance relative to the value's
    /// magnitude where f64 cannot resolve `tol` (|V| beyond ~1e5 at the default); the value
    /// error is then at most that floor / (1 - gamma).
    pub tol: f64,
    /// Cap on iterations (Newton steps or sweeps), default 10_000, at most
    /// [`MAX_ITER_LIMIT`].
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
    pub(crate) tol: f64,
    pub(crate) max_iter: usize,
    pub(crate) method: SoftMethod,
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
        if !(1..=MAX_ITER_LIMIT).contains(&self.max_iter) {
            return Err(IrlError::Parameter {
                name: "max_iter",
                value: self.max_iter as f64,
                expected: "between 1 and 10^7 (MAX_ITER_LIMIT)",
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

/// [`SoftViParams::default`], validated (its values pass [`SoftViParams::check`]).
impl Default for SoftVi {
    fn default() -> Self {
        let p = SoftViParams::default();
        SoftVi {
            tol: p.tol,
            max_iter: p.max_iter,
            method: p.method,
        }
    }
}

/// Work counters of the last solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolveStats {
    /// Bellman evaluations (each costs one `exp` per available pair).
    pub bellman_evaluations: usize,
    /// Banded LU factorisations.
    pub factorisations: usize,
    /// The method that ran (in [`SoftSolver::totals`]: that of the last solve): the one asked
    /// for, except [`SoftMethod::Sweeps`] in place of Newton when the banded LU is not
    /// [`BandOrdering::worth_factoring`] (module docs).
    pub method: SoftMethod,
}

/// A warm-startable soft value iteration solver for one MDP. Each [`SoftSolver::solve`] starts
/// from the previous solution.
///
/// The Bellman evaluation works on action-major tables (`[A * S]`, `_t` fields) so that the max,
/// the `exp`s, the sums over actions and the `ln`s all run over contiguous per-action slices
/// (vectorised); the state-major `[S * A]` policy is written from them when the solve ends (and
/// before a factorisation, which reads it).
#[derive(Debug, Clone)]
pub struct SoftSolver<'m> {
    mdp: &'m Mdp,
    params: SoftVi,
    v: Vec<f64>,
    next_v: Vec<f64>,
    /// pi, `[S * A]`, as of the last [`SoftSolver::write_state_major`].
    policy: Vec<f64>,
    /// Q, pi, r and the availability mask (1 or 0), `[A * S]`.
    q_t: Vec<f64>,
    policy_t: Vec<f64>,
    reward_t: Vec<f64>,
    /// r of the last converged solve, `[A * S]` (for [`SoftSolver::predict`]).
    last_reward_t: Vec<f64>,
    /// Whether V, pi and `last_reward_t` are a converged solution.
    converged: bool,
    mask_t: Vec<f64>,
    /// The transitions in the layout the Bellman evaluation reads.
    transitions: Layout,
    /// V with zeros around it, for the shifted reads of [`Layout::ByDiagonal`].
    v_padded: Vec<f64>,
    /// E[V(s')] per pair, `[A * S]`.
    expected: Vec<f64>,
    /// max_a Q(s, a) and sum_a exp(Q(s, a) - max), per state.
    best: Vec<f64>,
    sums: Vec<f64>,
    p_values: Vec<f64>,
    lu: Option<BandLu>,
    ordering: Option<BandOrdering>,
    has_factor: bool,
    /// (64 + longest transition row) * eps: the residual floor per unit of ||B(V)||_inf.
    resolution: f64,
    residual: Vec<f64>,
    scratch: Vec<f64>,
    /// Work of every solve since construction.
    totals: SolveStats,
    stats: SolveStats,
}

impl<'m> SoftSolver<'m> {
    pub fn new(mdp: &'m Mdp, params: SoftVi) -> Self {
        let (n, a) = (mdp.n_states(), mdp.n_actions());
        let nnz = mdp.policy_pattern().1.len();
        let resolution = resolution(mdp);
        let mut mask_t = vec![0.0; n * a];
        for s in 0..n {
            for b in mdp.available_actions(s) {
                mask_t[b * n + s] = 1.0;
            }
        }
        SoftSolver {
            mdp,
            params,
            v: vec![0.0; n],
            next_v: vec![0.0; n],
            policy: vec![0.0; n * a],
            q_t: vec![0.0; n * a],
            policy_t: vec![0.0; n * a],
            reward_t: vec![0.0; n * a],
            last_reward_t: vec![0.0; n * a],
            converged: false,
            mask_t,
            transitions: Layout::of(mdp),
            v_padded: Vec::new(),
            expected: vec![0.0; n * a],
            best: vec![0.0; n],
            sums: vec![0.0; n],
            p_values: vec![0.0; nnz],
            lu: None,
            ordering: None,
            has_factor: false,
            resolution,
            residual: vec![0.0; n],
            scratch: Vec::with_capacity(n),
            totals: SolveStats::default(),
            stats: SolveStats::default(),
        }
    }

    /// Forget the warm start (the next solve starts from V = 0).
    pub fn reset(&mut self) {
        self.v.fill(0.0);
        self.has_factor = false;
        self.converged = false;
    }

    /// Solve for the reward table `reward[s * A + a]` (see [`Mdp::reward`]; entries of
    /// unavailable pairs are ignored, those of available pairs must be finite).
    pub fn solve(&mut self, reward: &[f64]) -> Result<(), IrlError> {
        if reward.len() != self.policy.len() {
            return Err(IrlError::RewardLength {
                expected: self.policy.len(),
                got: reward.len(),
            });
        }
        let (n, n_a) = (self.mdp.n_states(), self.mdp.n_actions());
        for (s, row) in reward.chunks_exact(n_a).enumerate() {
            for (a, &r) in row.iter().enumerate() {
                self.reward_t[a * n + s] = r;
            }
        }
        self.solve_current_reward()
    }

    /// Solve for the reward <w, phi(s, a)> (the same as `solve(&mdp.reward(w))`, without the
    /// state-major table: with state-only features one dot product per state).
    pub fn solve_weights(&mut self, w: &[f64]) -> Result<(), IrlError> {
        let n = self.mdp.n_states();
        let reward_t = &mut self.reward_t;
        self.mdp
            .for_each_reward(w, |s, a, r| reward_t[a * n + s] = r);
        self.solve_current_reward()
    }

    fn solve_current_reward(&mut self) -> Result<(), IrlError> {
        let requested = self.params.method;
        let method = match requested {
            SoftMethod::Newton if self.band_fits() => SoftMethod::Newton,
            SoftMethod::Newton | SoftMethod::Sweeps => SoftMethod::Sweeps,
        };
        self.stats = SolveStats {
            method,
            ..SolveStats::default()
        };
        let out = self.check_reward().and_then(|()| match method {
            SoftMethod::Sweeps => self.solve_sweeps(),
            SoftMethod::Newton => self.solve_newton(),
        });
        self.write_state_major();
        let out = out.and_then(|()| {
            finite_max_abs("policy pi(a|s), index s * A + a", &self.policy).map(|_| ())
        });
        self.converged = out.is_ok();
        if self.converged {
            self.last_reward_t.clone_from(&self.reward_t);
        }
        if matches!(out, Err(IrlError::NonFiniteResult { .. })) {
            // Do not warm-start the next solve from an overflowed V.
            self.reset();
        }
        self.totals.bellman_evaluations += self.stats.bellman_evaluations;
        self.totals.factorisations += self.stats.factorisations;
        self.totals.method = method;
        out
    }

    /// Whether Newton's banded LU is [`BandOrdering::worth_factoring`] against the sweeps
    /// (the ordering is made once, on the first call).
    fn band_fits(&mut self) -> bool {
        let mdp = self.mdp;
        self.ordering
            .get_or_insert_with(|| {
                let (row_start, cols) = mdp.policy_pattern();
                BandOrdering::for_pattern(mdp.n_states(), row_start, cols)
            })
            .worth_factoring(sweeps_work(mdp))
    }

    /// Every available pair's reward is finite.
    fn check_reward(&self) -> Result<(), IrlError> {
        let n = self.mdp.n_states();
        let n_a = self.mdp.n_actions();
        let finite = self
            .reward_t
            .iter()
            .zip(&self.mask_t)
            .all(|(r, &m)| m == 0.0 || r.is_finite());
        if finite {
            return Ok(());
        }
        for (i, (&r, &m)) in self.reward_t.iter().zip(&self.mask_t).enumerate() {
            if m != 0.0 && !r.is_finite() {
                return Err(IrlError::NonFiniteResult {
                    quantity: "reward r(s, a), index s * A + a",
                    index: (i % n) * n_a + i / n,
                    value: r,
                });
            }
        }
        Ok(())
    }

    /// The stopping residual after a Bellman evaluation with residual `res`:
    /// max(`tol_stop`, resolution * ||B(V)||_inf) (module docs); an error when B(V) or the
    /// residual is not finite.
    fn stop(&self, res: f64, tol_stop: f64) -> Result<f64, IrlError> {
        let scale = finite_max_abs("soft value V(s), index s", &self.next_v)?;
        if !res.is_finite() {
            finite_max_abs("soft value V(s), index s", &self.v)?;
            let (index, value) = self
                .next_v
                .iter()
                .zip(&self.v)
                .map(|(b, v)| b - v)
                .enumerate()
                .find(|(_, d)| !d.is_finite())
                .unwrap_or((0, res));
            return Err(IrlError::NonFiniteResult {
                quantity: "soft Bellman residual B(V)(s) - V(s), index s",
                index,
                value,
            });
        }
        Ok(tol_stop.max(self.resolution * scale))
    }

    /// After a converged solve, a first-order step for the new reward in place of the first
    /// Bellman evaluation: B_new(V) - V = sum_a pi(a|s) (r_new - r_old)(s, a) + O(|dr|^2), since
    /// B_old(V) = V, so one solve with the current factors moves V most of the way (the chord
    /// step the first evaluation would have led to, without it). Returns the size of the
    /// predicted residual, for the refactorisation test of the first iteration.
    fn predict(&mut self) -> Option<f64> {
        if !(self.converged && self.has_factor) {
            return None;
        }
        let n = self.mdp.n_states();
        let rhs = &mut self.residual;
        rhs.fill(0.0);
        for ((p, r), old) in self
            .policy_t
            .chunks_exact(n)
            .zip(self.reward_t.chunks_exact(n))
            .zip(self.last_reward_t.chunks_exact(n))
        {
            for (((x, &p), &r), &o) in rhs.iter_mut().zip(p).zip(r).zip(old) {
                *x += p * (r - o);
            }
        }
        let size = rhs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let lu = self.lu.as_ref().expect("has_factor");
        lu.solve(rhs, &mut self.scratch);
        for (v, d) in self.v.iter_mut().zip(rhs.iter()) {
            *v += d;
        }
        Some(size)
    }

    /// Copy pi of the last Bellman evaluation into the `[S * A]` table.
    fn write_state_major(&mut self) {
        let (n, n_a) = (self.mdp.n_states(), self.mdp.n_actions());
        for (s, p) in self.policy.chunks_exact_mut(n_a).enumerate() {
            for (a, p) in p.iter_mut().enumerate() {
                *p = self.policy_t[a * n + s];
            }
        }
    }

    fn solve_sweeps(&mut self) -> Result<(), IrlError> {
        let tol_stop = self.params.tol * (1.0 - self.mdp.gamma());
        let (mut last, mut stop) = (f64::INFINITY, tol_stop);
        for _ in 0..self.params.max_iter {
            let res = self.bellman();
            stop = self.stop(res, tol_stop)?;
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

    fn solve_newton(&mut self) -> Result<(), IrlError> {
        let gamma = self.mdp.gamma();
        let tol_stop = self.params.tol * (1.0 - gamma);
        let mut previous = self.predict().unwrap_or(f64::INFINITY);
        let (mut last, mut stop) = (f64::INFINITY, tol_stop);
        for _ in 0..self.params.max_iter {
            let res = self.bellman();
            last = res;
            stop = self.stop(res, tol_stop)?;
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
    fn bellman(&mut self) -> f64 {
        bellman(self)
    }

    fn factor_current_policy(&mut self) {
        self.stats.factorisations += 1;
        let mdp = self.mdp;
        let (row_start, cols) = mdp.policy_pattern();
        let mut p_values = std::mem::take(&mut self.p_values);
        self.policy_matrix_of_last_evaluation(&mut p_values);
        self.p_values = p_values;
        let ordering = self
            .ordering
            .get_or_insert_with(|| BandOrdering::for_pattern(mdp.n_states(), row_start, cols));
        let lu = self.lu.get_or_insert_with(|| BandLu::new(ordering));
        lu.factor_i_minus_gamma_p(mdp.gamma(), row_start, cols, &self.p_values);
        self.has_factor = true;
    }

    /// P_pi(s, s') of the last solve's policy on the MDP's policy pattern (what
    /// [`fill_policy_matrix`] gives for [`SoftSolver::policy`], from the solver's own tables:
    /// by diagonal when the MDP has them).
    pub fn policy_matrix(&self, out: &mut [f64]) {
        match (&self.transitions, self.mdp.policy_diagonals()) {
            (Layout::ByDiagonal(t), Some(d)) => {
                policy_matrix_by_diagonal(t, d, &self.policy_t, self.mdp.n_states(), out)
            }
            _ => fill_policy_matrix(self.mdp, &self.policy, out),
        }
    }

    /// [`SoftSolver::policy_matrix`] in the middle of a solve.
    fn policy_matrix_of_last_evaluation(&mut self, out: &mut [f64]) {
        if !matches!(self.transitions, Layout::ByDiagonal(_)) {
            self.write_state_major();
        }
        self.policy_matrix(out);
    }

    /// V of the last solve.
    pub fn value(&self) -> &[f64] {
        &self.v
    }
    /// pi(a|s) of the last solve, `[S * A]`, zero on unavailable pairs.
    pub fn policy(&self) -> &[f64] {
        &self.policy
    }
    /// log pi(a|s) = Q(s, a) - V(s) of the last solve, `[S * A]`, -inf on unavailable pairs.
    pub fn log_policy(&self) -> Vec<f64> {
        let (n, n_a) = (self.mdp.n_states(), self.mdp.n_actions());
        (0..n * n_a)
            .map(|i| {
                let (s, a) = (i / n_a, i % n_a);
                let q = self.q_t[a * n + s];
                if q == f64::NEG_INFINITY {
                    q
                } else {
                    q - self.v[s]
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

multiversion! {
/// Q = r + gamma T V, next_v = B(V), policy = softmax Q, on the action-major tables; returns
/// ||B(V) - V||_inf.
fn bellman / bellman_with(solver: &mut SoftSolver<'_>) -> f64 {
    solver.stats.bellman_evaluations += 1;
    let mdp = solver.mdp;
    let gamma = mdp.gamma();
    let n = mdp.n_states();
    let v: &[f64] = &solver.v[..n];
    let last = n - 1;
    // E V(s') per pair, action-major, by the MDP's layout; then Q from it.
    let ev = &mut solver.expected;
    match &solver.transitions {
        Layout::ByDiagonal(t) => {
            // sum_k T(s + o_k | s, a) V(s + o_k): shifted contiguous reads.
            let vp = &mut solver.v_padded;
            vp.clear();
            vp.resize(t.front, 0.0);
            vp.extend_from_slice(v);
            vp.resize(t.front + n + t.back, 0.0);
            ev.fill(0.0);
            for (a, ev) in ev.chunks_exact_mut(n).enumerate() {
                for &k in &t.used[a] {
                    let at = (a * t.offsets.len() + k) * n;
                    let from = (t.front as isize + t.offsets[k]) as usize;
                    for ((e, &p), &x) in ev
                        .iter_mut()
                        .zip(&t.prob[at..at + n])
                        .zip(&vp[from..from + n])
                    {
                        *e += p * x;
                    }
                }
            }
        }
        Layout::Single(single) => {
            // (`min` spares the bounds check; LLVM still gathers one by one)
            for (e, &next) in ev.iter_mut().zip(single) {
                *e = v[next.min(last)];
            }
        }
        Layout::Padded(ell) => {
            // Entry by entry of each row, in row order, padded entries adding exact zeros.
            ev.fill(0.0);
            for (a, ev) in ev.chunks_exact_mut(n).enumerate() {
                for k in 0..ell.width {
                    let at = (a * ell.width + k) * n;
                    for ((e, &p), &next) in ev
                        .iter_mut()
                        .zip(&ell.prob[at..at + n])
                        .zip(&ell.next[at..at + n])
                    {
                        *e += p * v[next.min(last)];
                    }
                }
            }
        }
    }
    for (((q, &r), &m), &e) in solver
        .q_t
        .iter_mut()
        .zip(&solver.reward_t)
        .zip(&solver.mask_t)
        .zip(ev.iter())
    {
        let x = r + gamma * e;
        *q = if m > 0.0 { x } else { f64::NEG_INFINITY };
    }
    let best = &mut solver.best;
    best.copy_from_slice(&solver.q_t[..n]);
    for q in solver.q_t.chunks_exact(n).skip(1) {
        for (b, &x) in best.iter_mut().zip(q) {
            *b = b.max(x);
        }
    }
    // e = exp(Q - max) on available pairs (the clamped exp of -inf is masked to an exact 0).
    solver.sums.fill(0.0);
    for (e, (q, m)) in solver.policy_t.chunks_exact_mut(n).zip(
        solver
            .q_t
            .chunks_exact(n)
            .zip(solver.mask_t.chunks_exact(n)),
    ) {
        for ((((e, &q), &m), &b), sum) in e
            .iter_mut()
            .zip(q)
            .zip(m)
            .zip(best.iter())
            .zip(solver.sums.iter_mut())
        {
            let x = exp_nonpositive(q - b) * m;
            *e = x;
            *sum += x;
        }
    }
    // pi = e / sum, B(V) = max + ln sum. The residual's max is taken in 4 lanes (exact).
    for (nv, (&b, &sum)) in solver.next_v.iter_mut().zip(best.iter().zip(&solver.sums)) {
        *nv = b + ln_positive(sum);
    }
    for sum in solver.sums.iter_mut() {
        *sum = 1.0 / *sum;
    }
    for e in solver.policy_t.chunks_exact_mut(n) {
        for (p, &inv) in e.iter_mut().zip(&solver.sums) {
            *p *= inv;
        }
    }
    max_abs_difference(&solver.next_v, v)
}
}

/// max_i |a_i - b_i|, in 4 independent lanes (the max of a set does not depend on the order).
#[inline(always)]
fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 4];
    let split = a.len() / 4 * 4;
    for (x, y) in a[..split].chunks_exact(4).zip(b[..split].chunks_exact(4)) {
        for k in 0..4 {
            lanes[k] = lanes[k].max((x[k] - y[k]).abs());
        }
    }
    for (x, y) in a[split..].iter().zip(&b[split..]) {
        lanes[0] = lanes[0].max((x - y).abs());
    }
    lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]))
}

/// max_i |x_i|, or an error naming the first entry that is not finite.
pub(crate) fn finite_max_abs(quantity: &'static str, xs: &[f64]) -> Result<f64, IrlError> {
    let mut max = 0.0f64;
    let mut finite = true;
    for &x in xs {
        max = max.max(x.abs());
        finite &= x.is_finite();
    }
    if finite {
        return Ok(max);
    }
    let (index, value) = xs
        .iter()
        .copied()
        .enumerate()
        .find(|(_, x)| !x.is_finite())
        .unwrap_or((0, f64::NAN));
    Err(IrlError::NonFiniteResult {
        quantity,
        index,
        value,
    })
}

/// Multiply-adds of the sweeps a banded Newton solve is weighed against: ln(1e-12) / ln(gamma)
/// sweeps (those that shrink the residual by 1e12), each a pass over the pairs and transitions.
fn sweeps_work(mdp: &Mdp) -> u64 {
    let sweeps = ((1e-12f64).ln() / mdp.gamma().ln()).ceil();
    let pass = (mdp.n_states() * mdp.n_actions() + mdp.n_transitions()) as f64;
    // `as` saturates.
    (sweeps * pass) as u64
}

/// (64 + the longest transition row) * eps: the residual floor of a Bellman evaluation per
/// unit of ||B(V)||_inf (module docs).
pub(crate) fn resolution(mdp: &Mdp) -> f64 {
    let longest = (0..mdp.n_states())
        .flat_map(|s| (0..mdp.n_actions()).map(move |a| (s, a)))
        .map(|(s, a)| mdp.row_range(s, a).len())
        .max()
        .unwrap_or(0);
    (RESOLUTION_ULPS + longest as f64) * f64::EPSILON
}
