//! Discounted occupancies and feature expectations mu_pi = E[sum_t gamma^t phi(s_t, a_t)].
//!
//! Exact: state visitation D(s) = sum_t gamma^t P(s_t = s) by forward propagation
//! d_{t+1} = P_pi^T d_t over a finite horizon (t = 0..H-1, the stationary policy), or by one
//! sparse solve (I - gamma P_pi^T) D = P0 for H = infinity; then
//! mu = sum_s D(s) sum_a pi(a|s) phi(s, a). Several start distributions propagate together.
//! Monte-Carlo: the mean empirical mu_xi of N sampled trajectories.
//!
//! Long finite horizons stop where f64 stops resolving the sum: every term of the sum
//! sum_{t<H} gamma^t x_t (x_t = d_t forward, P_pi^t phi_pi backward) has entries at most B, so
//! the terms from t on add at most gamma^t B / (1 - gamma). The recursion stops at the first t
//! where that tail is at most eps/2 times the first term's largest entry b0 (half an ulp of
//! it; eps = f64::EPSILON): forward B is the start's mass and b0 its largest entry (a lower
//! bound of the result's largest entry, the terms being non-negative), backward B = b0 =
//! max |phi_pi|. At gamma = 0.9 that is t ~ 360 plus ln(B / b0) / 0.105 (the paper's horizons
//! of 20 and 40 never reach it), so a horizon of 10^9 costs what ~400 steps do and gives the
//! same numbers as any horizon past the cut. Monte-Carlo samples at most as many steps.
//! The infinite horizon uses the same truncated series in place of the banded solve when the
//! band is not [`BandOrdering::worth_factoring`] against it.

use rand::Rng;

use super::IrlError;
use super::band::{BandLu, BandOrdering};
use super::sample::{sample_categorical, walk};
use super::simd::multiversion;
use super::soft_vi::fill_policy_matrix;
use crate::mdp::{Diagonals, Mdp, Trajectory};

/// Horizon of a feature expectation: t = 0..H-1, or the infinite discounted sum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Horizon {
    Finite(usize),
    Infinite,
}

impl Horizon {
    /// Number of steps to sample for Monte-Carlo: H, or where gamma^t drops below 1e-12; at
    /// most [`resolved_steps`] (the module's truncation rule with B = b0).
    pub fn sampled_steps(self, gamma: f64) -> usize {
        match self {
            Horizon::Finite(h) => h.min(resolved_steps(gamma)),
            Horizon::Infinite => ((1e-12f64).ln() / gamma.ln()).ceil() as usize,
        }
    }
}

/// The first t with gamma^t / (1 - gamma) <= eps / 2: past it a discounted sum whose terms
/// are bounded by its first term's largest entry can no longer change (module docs).
pub fn resolved_steps(gamma: f64) -> usize {
    let t = ((f64::EPSILON / 2.0 * (1.0 - gamma)).ln() / gamma.ln()).ceil();
    // `as` saturates (and maps NaN to 0); at least one term.
    (t as usize).max(1)
}

/// The truncation rule of the module docs for one sum: the tail from step t on is negligible
/// once gamma^t * `factor` <= `threshold`.
#[derive(Debug, Clone, Copy)]
struct Tail {
    /// B / (1 - gamma).
    factor: f64,
    /// eps / 2 * b0.
    threshold: f64,
}

impl Tail {
    fn new(gamma: f64, bound: f64, first: f64) -> Tail {
        let factor = bound / (1.0 - gamma);
        let threshold = f64::EPSILON / 2.0 * first;
        if factor.is_finite() && threshold.is_finite() {
            Tail { factor, threshold }
        } else {
            // A start that is not finite gives a result that is not finite after one term;
            // stop there rather than never.
            Tail {
                factor: 0.0,
                threshold: 0.0,
            }
        }
    }

    /// Forward propagation of a start distribution: B = its mass, b0 = its largest entry.
    fn of_start(gamma: f64, start: &[f64]) -> Tail {
        let mass: f64 = start.iter().map(|x| x.abs()).sum();
        let first = start.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        Tail::new(gamma, mass, first)
    }

    /// Whether the terms from the one weighted `g` = gamma^t on can be dropped.
    fn negligible(self, g: f64) -> bool {
        g * self.factor <= self.threshold
    }
}

/// Discounted state visitation over `horizon` steps for several start distributions at once,
/// with P_pi given by its values on the MDP's policy pattern. When the pattern lies on a few
/// diagonals (gridworlds) each step pulls d_{t+1}(t) = sum_k P(t - o_k, t) d_t(t - o_k) from
/// shifted contiguous slices, a block of states at a time; otherwise it gathers
/// d_{t+1}(s') = sum_s P(s, s') d_t(s) column by column of P (no scattered writes), one or two
/// starts per pass.
pub fn visitation_finite(
    mdp: &Mdp,
    p_values: &[f64],
    starts: &[&[f64]],
    horizon: usize,
) -> Vec<Vec<f64>> {
    let gamma = mdp.gamma();
    if let Some(diagonals) = mdp.policy_diagonals() {
        let pulled = Pulled::new(diagonals, mdp.n_states(), p_values);
        return starts
            .iter()
            .map(|start| {
                let tail = Tail::of_start(gamma, start);
                propagate_diagonals(&pulled, start, gamma, horizon, tail)
            })
            .collect();
    }
    let (col_start, rows, slot) = mdp.policy_pattern_transpose();
    let pt: Vec<f64> = slot.iter().map(|&e| p_values[e]).collect();
    let t = (col_start, rows, pt.as_slice());
    let mut out = Vec::with_capacity(starts.len());
    for pair in starts.chunks(2) {
        match pair {
            [a, b] => {
                let tails = [Tail::of_start(gamma, a), Tail::of_start(gamma, b)];
                let (x, y) = propagate::<true>(t, a, b, gamma, horizon, tails);
                out.push(x);
                out.push(y);
            }
            [a] => {
                let tail = Tail::of_start(gamma, a);
                out.push(propagate::<false>(t, a, a, gamma, horizon, [tail, tail]).0);
            }
            _ => {}
        }
    }
    out
}

/// States per block of the diagonal propagation (a block's sums stay in registers).
const BLOCK: usize = 32;

/// P_pi by diagonals, indexed by destination: `values[k * padded + t]` = P(t - o_k, t), zero
/// where that is no entry, for `t` in `0..padded` (the states rounded up to whole blocks).
struct Pulled<'a> {
    offsets: &'a [isize],
    n: usize,
    padded: usize,
    /// Zeros kept before and after the states so that every shifted read is in range.
    front: usize,
    back: usize,
    values: Vec<f64>,
}

impl<'a> Pulled<'a> {
    fn new(diagonals: &'a Diagonals, n: usize, p_values: &[f64]) -> Self {
        let padded = n.next_multiple_of(BLOCK);
        let offsets = diagonals.offsets.as_slice();
        let mut values = vec![0.0; offsets.len() * padded];
        for (k, (&o, &(lo, hi))) in offsets.iter().zip(&diagonals.rows).enumerate() {
            for s in lo..hi {
                let e = diagonals.slot[k * n + s];
                if e != Diagonals::ABSENT {
                    values[k * padded + (s as isize + o) as usize] = p_values[e];
                }
            }
        }
        Pulled {
            offsets,
            n,
            padded,
            front: offsets.iter().copied().max().unwrap_or(0).max(0) as usize,
            back: (-offsets.iter().copied().min().unwrap_or(0)).max(0) as usize,
            values,
        }
    }
}

multiversion! {
/// Propagate `start` with P_pi by diagonals: d_{t+1}(t) = sum_k P(t - o_k, t) d_t(t - o_k),
/// block by block of destinations, the diagonals in ascending order; for `horizon` steps or
/// until `tail` is negligible.
fn propagate_diagonals / propagate_diagonals_with(
    p: &Pulled<'_>,
    start: &[f64],
    gamma: f64,
    horizon: usize,
    tail: Tail,
) -> Vec<f64> {
    let (n, front) = (p.n, p.front);
    let len = front + p.padded + p.back;
    let mut d = vec![0.0; len];
    d[front..front + n].copy_from_slice(start);
    let mut next = vec![0.0; len];
    let mut acc = vec![0.0; n];
    let mut g = 1.0;
    for t in 0..horizon {
        for (a, &x) in acc.iter_mut().zip(&d[front..front + n]) {
            *a += g * x;
        }
        if t + 1 == horizon {
            break;
        }
        for b in (0..p.padded).step_by(BLOCK) {
            let mut sum = [0.0f64; BLOCK];
            for (k, &o) in p.offsets.iter().enumerate() {
                let pv: &[f64; BLOCK] = p.values[k * p.padded + b..k * p.padded + b + BLOCK]
                    .try_into()
                    .expect("whole blocks");
                let from = ((front + b) as isize - o) as usize;
                let x: &[f64; BLOCK] = d[from..from + BLOCK]
                    .try_into()
                    .expect("padded on both sides");
                for r in 0..BLOCK {
                    sum[r] += pv[r] * x[r];
                }
            }
            next[front + b..front + b + BLOCK].copy_from_slice(&sum);
        }
        std::mem::swap(&mut d, &mut next);
        g *= gamma;
        if tail.negligible(g) {
            break;
        }
    }
    acc
}
}

/// The transposed pattern of P_pi with its values: column starts, source rows, values.
type Transposed<'a> = (&'a [usize], &'a [usize], &'a [f64]);

/// Propagate `a` (and `b` when `TWO`), each until its tail is negligible or for `horizon`
/// steps.
fn propagate<const TWO: bool>(
    (col_start, rows, pt): Transposed<'_>,
    a: &[f64],
    b: &[f64],
    gamma: f64,
    horizon: usize,
    tails: [Tail; 2],
) -> (Vec<f64>, Vec<f64>) {
    let n = a.len();
    let (mut da, mut db) = (a.to_vec(), b.to_vec());
    let (mut acc_a, mut acc_b) = (vec![0.0; n], vec![0.0; n]);
    let (mut na, mut nb) = (vec![0.0; n], vec![0.0; n]);
    let mut g = 1.0;
    // Whether each sum still takes terms (the module's truncation rule).
    let (mut live_a, mut live_b) = (true, TWO);
    for t in 0..horizon {
        if live_a {
            for s in 0..n {
                acc_a[s] += g * da[s];
            }
        }
        if live_b {
            for s in 0..n {
                acc_b[s] += g * db[s];
            }
        }
        if t + 1 == horizon {
            break;
        }
        for c in 0..n {
            let (mut x, mut y) = (0.0, 0.0);
            let r = col_start[c]..col_start[c + 1];
            for (&p, &s) in pt[r.clone()].iter().zip(&rows[r]) {
                x += p * da[s];
                if TWO {
                    y += p * db[s];
                }
            }
            na[c] = x;
            if TWO {
                nb[c] = y;
            }
        }
        std::mem::swap(&mut da, &mut na);
        if TWO {
            std::mem::swap(&mut db, &mut nb);
        }
        g *= gamma;
        live_a &= !tails[0].negligible(g);
        live_b &= !tails[1].negligible(g);
        if !(live_a || live_b) {
            break;
        }
    }
    (acc_a, if TWO { acc_b } else { Vec::new() })
}

/// Discounted state visitation for the infinite horizon, by one sparse solve, or by
/// [`visitation_series`] when the band is not [`BandOrdering::worth_factoring`] against the
/// series' [`resolved_steps`] passes over P_pi.
pub fn visitation_infinite(mdp: &Mdp, p_values: &[f64], start: &[f64]) -> Vec<f64> {
    let (row_start, cols) = mdp.policy_pattern();
    let ordering = BandOrdering::for_pattern(mdp.n_states(), row_start, cols);
    let series_work =
        (resolved_steps(mdp.gamma()) as u64).saturating_mul((cols.len() + mdp.n_states()) as u64);
    if !ordering.worth_factoring(series_work) {
        return visitation_series(mdp, p_values, start);
    }
    let mut lu = BandLu::new(&ordering);
    lu.factor_i_minus_gamma_p(mdp.gamma(), row_start, cols, p_values);
    let mut x = start.to_vec();
    lu.solve_transpose(&mut x, &mut Vec::new());
    x
}

/// The infinite-horizon visitation as the series sum_t gamma^t (P_pi^T)^t P0, propagated until
/// its tail is below f64's resolution (module docs): the iterative solve, linear in the
/// transitions, for MDPs whose band is too wide to factor.
pub fn visitation_series(mdp: &Mdp, p_values: &[f64], start: &[f64]) -> Vec<f64> {
    visitation_finite(mdp, p_values, &[start], usize::MAX)
        .pop()
        .unwrap_or_default()
}

/// mu = sum_s D(s) sum_a pi(a|s) phi(s, a) for a visitation D.
pub fn features_from_visitation(mdp: &Mdp, policy: &[f64], visitation: &[f64]) -> Vec<f64> {
    let d = mdp.n_features();
    let mut mu = vec![0.0; d];
    if let Some(phi) = mdp.state_features() {
        let flat = phi.as_slice().expect("state features are standard layout");
        for (row, &w) in flat.chunks_exact(d).zip(visitation) {
            if w != 0.0 {
                for (m, x) in mu.iter_mut().zip(row) {
                    *m += w * x;
                }
            }
        }
        return mu;
    }
    let n_a = mdp.n_actions();
    let flat = mdp
        .features()
        .as_slice()
        .expect("features are standard layout");
    for (s, &w) in visitation.iter().enumerate() {
        if w == 0.0 {
            continue;
        }
        for a in 0..n_a {
            let c = w * policy[s * n_a + a];
            if c == 0.0 {
                continue;
            }
            let row = &flat[(s * n_a + a) * d..(s * n_a + a + 1) * d];
            for (m, x) in mu.iter_mut().zip(row) {
                *m += c * x;
            }
        }
    }
    mu
}

/// Exact feature expectation of `policy` (`[S * A]`) from `start` (see
/// [`try_feature_expectation`] for the checked form).
pub fn feature_expectation(mdp: &Mdp, policy: &[f64], start: &[f64], horizon: Horizon) -> Vec<f64> {
    let mut p = vec![0.0; mdp.policy_pattern().1.len()];
    fill_policy_matrix(mdp, policy, &mut p);
    let visits = match horizon {
        Horizon::Finite(h) => visitation_finite(mdp, &p, &[start], h)
            .pop()
            .unwrap_or_default(),
        Horizon::Infinite => visitation_infinite(mdp, &p, start),
    };
    features_from_visitation(mdp, policy, &visits)
}

/// [`feature_expectation`], with an error when an entry is not finite (features so large
/// that the discounted sum overflows, or a policy that is not finite).
pub fn try_feature_expectation(
    mdp: &Mdp,
    policy: &[f64],
    start: &[f64],
    horizon: Horizon,
) -> Result<Vec<f64>, IrlError> {
    let mu = feature_expectation(mdp, policy, start, horizon);
    check_finite_features(mu)
}

/// `mu`, or an error naming its first entry that is not finite.
pub fn check_finite_features(mu: Vec<f64>) -> Result<Vec<f64>, IrlError> {
    match mu.iter().position(|x| !x.is_finite()) {
        None => Ok(mu),
        Some(index) => Err(IrlError::NonFiniteResult {
            quantity: "feature expectation mu[k], index k",
            index,
            value: mu.get(index).copied().unwrap_or(f64::NAN),
        }),
    }
}

/// Empirical mu_xi = sum_t gamma^t phi(s_t, a_t) of one trajectory.
pub fn trajectory_features(mdp: &Mdp, trajectory: &Trajectory) -> Vec<f64> {
    let d = mdp.n_features();
    let phi = mdp.features();
    let mut mu = vec![0.0; d];
    let mut g = 1.0;
    for &(s, a) in &trajectory.steps {
        for (k, m) in mu.iter_mut().enumerate() {
            *m += g * phi[[s, a, k]];
        }
        g *= mdp.gamma();
    }
    mu
}

/// mu_Xi: the mean of mu_xi over a set (zero vector for an empty set).
pub fn mean_features<'a>(
    mdp: &Mdp,
    trajectories: impl IntoIterator<Item = &'a Trajectory>,
) -> Vec<f64> {
    let mut mu = vec![0.0; mdp.n_features()];
    let mut n = 0usize;
    for t in trajectories {
        for (m, x) in mu.iter_mut().zip(trajectory_features(mdp, t)) {
            *m += x;
        }
        n += 1;
    }
    if n > 0 {
        mu.iter_mut().for_each(|m| *m /= n as f64);
    }
    mu
}

/// Monte-Carlo feature expectation: the mean mu_xi of `n_rollouts` trajectories of `policy`,
/// starts drawn from `start`, each of [`Horizon::sampled_steps`] steps, its mu_xi summed as it
/// is walked (no trajectory is stored). The work is `n_rollouts` times the steps: the
/// training loop accepts at most `teach::train::MAX_MC_ROLLOUTS` of them.
pub fn feature_expectation_mc(
    mdp: &Mdp,
    policy: &[f64],
    start: &[f64],
    horizon: Horizon,
    n_rollouts: usize,
    rng: &mut impl Rng,
) -> Vec<f64> {
    let steps = horizon.sampled_steps(mdp.gamma());
    let (d, gamma) = (mdp.n_features(), mdp.gamma());
    let phi = mdp.features();
    let mut mu = vec![0.0; d];
    let mut one = vec![0.0; d];
    for _ in 0..n_rollouts {
        let s0 = sample_categorical(start, rng);
        // mu_xi as `trajectory_features` computes it, term by term in the same order.
        one.fill(0.0);
        let mut g = 1.0;
        walk(mdp, policy, s0, steps, 0.0, rng, |s, a| {
            for (k, m) in one.iter_mut().enumerate() {
                *m += g * phi[[s, a, k]];
            }
            g *= gamma;
        });
        for (m, &x) in mu.iter_mut().zip(&one) {
            *m += x;
        }
    }
    mu.iter_mut().for_each(|m| *m /= n_rollouts.max(1) as f64);
    mu
}

/// mu from every start state at once, `[S * d]` row-major: the backward recursion
/// M_{k+1}(s) = phi_pi(s) + gamma sum_s' P_pi(s, s') M_k(s'), M_0 = 0, run for `horizon` steps
/// or until its tail gamma^k max|phi_pi| / (1 - gamma) is at most eps/2 max|phi_pi| (module
/// docs; k >= [`resolved_steps`]).
pub fn features_from_each_start(
    mdp: &Mdp,
    policy: &[f64],
    p_values: &[f64],
    horizon: usize,
) -> Vec<f64> {
    let (n, n_a, d) = (mdp.n_states(), mdp.n_actions(), mdp.n_features());
    let mut phi_pi = vec![0.0; n * d];
    if let Some(phi) = mdp.state_features() {
        phi_pi.copy_from_slice(phi.as_slice().expect("state features are standard layout"));
    } else {
        let flat = mdp
            .features()
            .as_slice()
            .expect("features are standard layout");
        for s in 0..n {
            for a in 0..n_a {
                let p = policy[s * n_a + a];
                if p != 0.0 {
                    let row = &flat[(s * n_a + a) * d..(s * n_a + a + 1) * d];
                    for (o, x) in phi_pi[s * d..(s + 1) * d].iter_mut().zip(row) {
                        *o += p * x;
                    }
                }
            }
        }
    }
    let (row_start, cols) = mdp.policy_pattern();
    let gamma = mdp.gamma();
    let mut m = vec![0.0; n * d];
    let mut next = vec![0.0; n * d];
    // B = b0 = max |phi_pi|: the rule does not depend on the features' scale.
    let tail = Tail::new(gamma, 1.0, 1.0);
    let mut g = 1.0;
    for _ in 0..horizon {
        if tail.negligible(g) {
            break;
        }
        g *= gamma;
        next.copy_from_slice(&phi_pi);
        for s in 0..n {
            let out = &mut next[s * d..(s + 1) * d];
            for e in row_start[s]..row_start[s + 1] {
                let c = gamma * p_values[e];
                for (o, x) in out.iter_mut().zip(&m[cols[e] * d..(cols[e] + 1) * d]) {
                    *o += c * x;
                }
            }
        }
        std::mem::swap(&mut m, &mut next);
    }
    m
}
