//! Tabular Markov decision processes: states, actions, sparse transitions, features, discount
//! and start distribution, validated once at construction.
//!
//! Owns the MDP representation and the paper's environments ([`grid`], [`hanoi`]). Pure: no
//! I/O, no clock, no logging. Must not import `irl`, `teach` or anything above them.

pub mod grid;
pub mod hanoi;
pub mod random;

use ndarray::{Array2, Array3};

/// Tolerance on the sum of a transition row or of the start distribution.
pub const PROBABILITY_TOL: f64 = 1e-9;

/// Why an MDP could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MdpError {
    #[error("n_states and n_actions must be positive (got {n_states} states, {n_actions} actions)")]
    Empty { n_states: usize, n_actions: usize },
    #[error("gamma must lie in (0, 1), got {gamma}")]
    Gamma { gamma: f64 },
    #[error("features must have shape [{n_states}][{n_actions}][d] with d >= 1, got {got:?}")]
    FeatureShape {
        n_states: usize,
        n_actions: usize,
        got: Vec<usize>,
    },
    #[error("feature phi({state}, {action})[{feature}] is not finite ({value})")]
    FeatureNotFinite {
        state: usize,
        action: usize,
        feature: usize,
        value: f64,
    },
    #[error("transition #{index} ({state}, {action}) -> {next}: {what}")]
    TransitionIndex {
        index: usize,
        state: usize,
        action: usize,
        next: usize,
        what: &'static str,
    },
    #[error(
        "transition #{index} ({state}, {action}) -> {next} has probability {p}, outside [0, 1]"
    )]
    TransitionProbability {
        index: usize,
        state: usize,
        action: usize,
        next: usize,
        p: f64,
    },
    #[error("transition probabilities of (state {state}, action {action}) sum to {sum}, not 1")]
    RowSum {
        state: usize,
        action: usize,
        sum: f64,
    },
    #[error("state {state} has no available action (add a transition row for at least one action)")]
    NoAction { state: usize },
    #[error("start distribution has {got} entries, expected {n_states}")]
    StartLength { n_states: usize, got: usize },
    #[error("start distribution entry {state} is {p}: must be finite and non-negative")]
    StartEntry { state: usize, p: f64 },
    #[error("start distribution sums to {sum}, not 1")]
    StartSum { sum: f64 },
    #[error("slip = {slip} is invalid: expected a probability in [0, 1]")]
    Slip { slip: f64 },
}

/// A validated tabular MDP. Transitions are stored sparsely, row by `(state, action)` pair; a
/// pair with an empty row is unavailable (as in the robot MDP, where only moves towards
/// adjacent states exist). Features are dense `[S, A, d]` and zero on unavailable pairs.
#[derive(Debug, Clone)]
pub struct Mdp {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    features: Array3<f64>,
    /// `[S, d]` when phi(s, a) is the same for every available action of every state.
    state_features: Option<Array2<f64>>,
    /// `row_start[s * A + a] .. row_start[s * A + a + 1]` indexes `next_state`/`next_prob`.
    row_start: Vec<usize>,
    next_state: Vec<usize>,
    next_prob: Vec<f64>,
    start: Vec<f64>,
    /// Sparsity pattern of the state-to-state matrix P_pi (union over actions), CSR.
    pattern_start: Vec<usize>,
    pattern_cols: Vec<usize>,
    /// For each transition entry, its slot in `pattern_cols`.
    entry_slot: Vec<usize>,
    /// The transposed pattern (by next state): column starts, source rows, and each
    /// transposed entry's slot in `pattern_cols`.
    pattern_t_start: Vec<usize>,
    pattern_t_rows: Vec<usize>,
    pattern_t_slot: Vec<usize>,
    /// The pattern by diagonals, when it lies on few of them (a gridworld's).
    diagonals: Option<Diagonals>,
}

/// The pattern of P_pi as a few diagonals: entry `(s, s + offsets[k])`. State-to-state
/// products then run over contiguous slices (they vectorise) instead of gathering by index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagonals {
    /// Column minus row of each diagonal, ascending.
    pub offsets: Vec<isize>,
    /// Rows `lo..hi` of each diagonal whose column is a state.
    pub rows: Vec<(usize, usize)>,
    /// `slot[k * S + s]`: the pattern slot of `(s, s + offsets[k])`, [`Diagonals::ABSENT`] when
    /// the pattern has no such entry.
    pub slot: Vec<usize>,
}

impl Diagonals {
    pub const ABSENT: usize = usize::MAX;
    /// At most this many diagonals, covering at most this many times the pattern's entries.
    const MAX_DIAGONALS: usize = 16;
    const MAX_FILL: usize = 2;

    fn of_pattern(n: usize, row_start: &[usize], cols: &[usize]) -> Option<Diagonals> {
        let mut offsets: Vec<isize> = Vec::new();
        for s in 0..n {
            for &c in &cols[row_start[s]..row_start[s + 1]] {
                let o = c as isize - s as isize;
                if let Err(pos) = offsets.binary_search(&o) {
                    if offsets.len() == Self::MAX_DIAGONALS {
                        return None;
                    }
                    offsets.insert(pos, o);
                }
            }
        }
        if offsets.len() * n > Self::MAX_FILL * cols.len() {
            return None;
        }
        let rows = offsets
            .iter()
            .map(|&o| {
                let lo = (-o).max(0) as usize;
                let hi = (n as isize - o.max(0)).max(lo as isize) as usize;
                (lo, hi)
            })
            .collect();
        let mut slot = vec![Self::ABSENT; offsets.len() * n];
        for s in 0..n {
            for e in row_start[s]..row_start[s + 1] {
                let o = cols[e] as isize - s as isize;
                let k = offsets.binary_search(&o).expect("collected above");
                slot[k * n + s] = e;
            }
        }
        Some(Diagonals {
            offsets,
            rows,
            slot,
        })
    }
}

/// Unchecked description of an MDP; [`MdpBuilder::build`] validates it.
#[derive(Debug, Clone)]
pub struct MdpBuilder {
    pub n_states: usize,
    pub n_actions: usize,
    /// Discount factor, in (0, 1).
    pub gamma: f64,
    /// `[S, A, d]` features phi(s, a).
    pub features: Array3<f64>,
    /// `(s, a, s', p)`; repeated `(s, a, s')` entries are summed.
    pub transitions: Vec<(usize, usize, usize, f64)>,
    /// Start distribution P0 over states.
    pub start: Vec<f64>,
}

impl MdpBuilder {
    /// Validate the description and build the MDP, stage by stage: sizes, discount and
    /// features; each transition entry; the entries grouped into rows (CSR), each row a
    /// distribution and each state with an action; the start distribution; then the features
    /// zeroed on unavailable pairs, and P_pi's pattern (with its transpose and diagonals).
    /// The first problem found is the error.
    pub fn build(self) -> Result<Mdp, MdpError> {
        let (n_s, n_a) = (self.n_states, self.n_actions);
        check_sizes(n_s, n_a, self.gamma, &self.features)?;
        check_entries(&self.transitions, n_s, n_a)?;
        let rows = TransitionRows::group(self.transitions, n_s, n_a);
        rows.check_distributions(n_s, n_a)?;
        check_start(&self.start, n_s)?;
        let features = zero_unavailable(self.features, &rows.row_start, n_a);
        let state_features = state_only_features(&features, &rows.row_start, n_a);
        let pattern = PolicyPattern::of(&rows, n_s, n_a);
        let transpose = PatternTranspose::of(n_s, &pattern.start, &pattern.cols);
        let diagonals = Diagonals::of_pattern(n_s, &pattern.start, &pattern.cols);
        Ok(Mdp {
            n_states: n_s,
            n_actions: n_a,
            gamma: self.gamma,
            features,
            state_features,
            row_start: rows.row_start,
            next_state: rows.next_state,
            next_prob: rows.next_prob,
            start: self.start,
            pattern_start: pattern.start,
            pattern_cols: pattern.cols,
            entry_slot: pattern.entry_slot,
            pattern_t_start: transpose.start,
            pattern_t_rows: transpose.rows,
            pattern_t_slot: transpose.slot,
            diagonals,
        })
    }
}

/// At least one state and one action, 0 < gamma < 1, features `[S, A, d]` with d >= 1 and
/// finite.
fn check_sizes(n_s: usize, n_a: usize, gamma: f64, features: &Array3<f64>) -> Result<(), MdpError> {
    if n_s == 0 || n_a == 0 {
        return Err(MdpError::Empty {
            n_states: n_s,
            n_actions: n_a,
        });
    }
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(MdpError::Gamma { gamma });
    }
    let shape = features.shape().to_vec();
    if shape[0] != n_s || shape[1] != n_a || shape[2] == 0 {
        return Err(MdpError::FeatureShape {
            n_states: n_s,
            n_actions: n_a,
            got: shape,
        });
    }
    for ((s, a, k), &v) in features.indexed_iter() {
        if !v.is_finite() {
            return Err(MdpError::FeatureNotFinite {
                state: s,
                action: a,
                feature: k,
                value: v,
            });
        }
    }
    Ok(())
}

/// Every `(s, a, s', p)` entry names a state, an action and a next state in range, and has
/// 0 <= p <= 1.
fn check_entries(
    transitions: &[(usize, usize, usize, f64)],
    n_s: usize,
    n_a: usize,
) -> Result<(), MdpError> {
    for (index, &(s, a, n, p)) in transitions.iter().enumerate() {
        let what = if s >= n_s {
            Some("state out of range")
        } else if a >= n_a {
            Some("action out of range")
        } else if n >= n_s {
            Some("next state out of range")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(MdpError::TransitionIndex {
                index,
                state: s,
                action: a,
                next: n,
                what,
            });
        }
        if !(0.0..=1.0).contains(&p) {
            return Err(MdpError::TransitionProbability {
                index,
                state: s,
                action: a,
                next: n,
                p,
            });
        }
    }
    Ok(())
}

/// The start distribution has one finite, non-negative entry per state and sums to 1.
fn check_start(start: &[f64], n_s: usize) -> Result<(), MdpError> {
    if start.len() != n_s {
        return Err(MdpError::StartLength {
            n_states: n_s,
            got: start.len(),
        });
    }
    for (s, &p) in start.iter().enumerate() {
        if !(p.is_finite() && p >= 0.0) {
            return Err(MdpError::StartEntry { state: s, p });
        }
    }
    let sum: f64 = start.iter().sum();
    if (sum - 1.0).abs() > PROBABILITY_TOL {
        return Err(MdpError::StartSum { sum });
    }
    Ok(())
}

/// The transitions by `(s, a)` row, CSR: `row_start[s * A + a] .. row_start[s * A + a + 1]`
/// indexes `next_state` / `next_prob`, sorted by next state, without repeats.
struct TransitionRows {
    row_start: Vec<usize>,
    next_state: Vec<usize>,
    next_prob: Vec<f64>,
}

impl TransitionRows {
    /// Group checked entries by (s, a), then by s', summing repeated `(s, a, s')` entries in
    /// their given order. Sorting makes the order canonical.
    fn group(mut entries: Vec<(usize, usize, usize, f64)>, n_s: usize, n_a: usize) -> Self {
        entries.sort_by_key(|x| (x.0, x.1, x.2));
        let mut row_start = vec![0usize; n_s * n_a + 1];
        let mut next_state = Vec::with_capacity(entries.len());
        let mut next_prob: Vec<f64> = Vec::with_capacity(entries.len());
        let mut last: Option<(usize, usize, usize)> = None;
        for &(s, a, n, p) in &entries {
            if last == Some((s, a, n)) {
                *next_prob.last_mut().expect("a previous entry exists") += p;
                continue;
            }
            last = Some((s, a, n));
            next_state.push(n);
            next_prob.push(p);
            row_start[s * n_a + a + 1] = next_state.len();
        }
        for i in 1..row_start.len() {
            row_start[i] = row_start[i].max(row_start[i - 1]);
        }
        TransitionRows {
            row_start,
            next_state,
            next_prob,
        }
    }

    /// Every non-empty row sums to 1 (within [`PROBABILITY_TOL`]) and every state has at least
    /// one non-empty row.
    fn check_distributions(&self, n_s: usize, n_a: usize) -> Result<(), MdpError> {
        let row_start = &self.row_start;
        for s in 0..n_s {
            let mut any = false;
            for a in 0..n_a {
                let r = row_start[s * n_a + a]..row_start[s * n_a + a + 1];
                if r.is_empty() {
                    continue;
                }
                any = true;
                let sum: f64 = self.next_prob[r].iter().sum();
                if (sum - 1.0).abs() > PROBABILITY_TOL {
                    return Err(MdpError::RowSum {
                        state: s,
                        action: a,
                        sum,
                    });
                }
            }
            if !any {
                return Err(MdpError::NoAction { state: s });
            }
        }
        Ok(())
    }
}

/// phi(s, a) = 0 on the pairs whose row is empty (unavailable).
fn zero_unavailable(mut features: Array3<f64>, row_start: &[usize], n_a: usize) -> Array3<f64> {
    let n_s = features.shape()[0];
    for s in 0..n_s {
        for a in 0..n_a {
            if row_start[s * n_a + a] == row_start[s * n_a + a + 1] {
                features.slice_mut(ndarray::s![s, a, ..]).fill(0.0);
            }
        }
    }
    features
}

/// The union pattern of P_pi (each state's next states over all its actions, sorted), CSR,
/// and where each transition entry lands in it.
struct PolicyPattern {
    start: Vec<usize>,
    cols: Vec<usize>,
    entry_slot: Vec<usize>,
}

impl PolicyPattern {
    fn of(rows: &TransitionRows, n_s: usize, n_a: usize) -> PolicyPattern {
        let (row_start, next_state) = (&rows.row_start, &rows.next_state);
        let mut pattern_start = vec![0usize; n_s + 1];
        let mut pattern_cols = Vec::new();
        let mut entry_slot = vec![0usize; next_state.len()];
        for s in 0..n_s {
            let lo = row_start[s * n_a];
            let hi = row_start[(s + 1) * n_a];
            let mut cols: Vec<usize> = next_state[lo..hi].to_vec();
            cols.sort_unstable();
            cols.dedup();
            let base = pattern_cols.len();
            for e in lo..hi {
                let k = cols
                    .binary_search(&next_state[e])
                    .expect("column is in the row pattern");
                entry_slot[e] = base + k;
            }
            pattern_cols.extend_from_slice(&cols);
            pattern_start[s + 1] = pattern_cols.len();
        }
        PolicyPattern {
            start: pattern_start,
            cols: pattern_cols,
            entry_slot,
        }
    }
}

/// The transpose of a CSR pattern (by column): column starts, each entry's source row, and
/// its slot in the pattern; entries of a column in row order.
struct PatternTranspose {
    start: Vec<usize>,
    rows: Vec<usize>,
    slot: Vec<usize>,
}

impl PatternTranspose {
    fn of(n_s: usize, pattern_start: &[usize], pattern_cols: &[usize]) -> PatternTranspose {
        let mut t_start = vec![0usize; n_s + 1];
        for &c in pattern_cols {
            t_start[c + 1] += 1;
        }
        for i in 0..n_s {
            t_start[i + 1] += t_start[i];
        }
        let mut fill = t_start.clone();
        let mut t_rows = vec![0usize; pattern_cols.len()];
        let mut t_slot = vec![0usize; pattern_cols.len()];
        for s in 0..n_s {
            for e in pattern_start[s]..pattern_start[s + 1] {
                let c = pattern_cols[e];
                t_rows[fill[c]] = s;
                t_slot[fill[c]] = e;
                fill[c] += 1;
            }
        }
        PatternTranspose {
            start: t_start,
            rows: t_rows,
            slot: t_slot,
        }
    }
}

impl Mdp {
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    pub fn n_features(&self) -> usize {
        self.features.shape()[2]
    }
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// `[S, A, d]` features, zero on unavailable pairs.
    pub fn features(&self) -> &Array3<f64> {
        &self.features
    }
    /// `[S, d]` state features when phi(s, a) does not depend on the (available) action.
    pub fn state_features(&self) -> Option<&Array2<f64>> {
        self.state_features.as_ref()
    }
    /// The start distribution P0.
    pub fn start(&self) -> &[f64] {
        &self.start
    }
    /// Whether action `a` can be taken in state `s`.
    pub fn is_available(&self, s: usize, a: usize) -> bool {
        let i = s * self.n_actions + a;
        self.row_start[i] < self.row_start[i + 1]
    }
    /// Available actions of `s`, in increasing order.
    pub fn available_actions(&self, s: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.n_actions).filter(move |&a| self.is_available(s, a))
    }
    /// `(next state, probability)` pairs of `(s, a)`, sorted by next state; empty if unavailable.
    pub fn transitions(&self, s: usize, a: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let i = s * self.n_actions + a;
        let r = self.row_start[i]..self.row_start[i + 1];
        self.next_state[r.clone()]
            .iter()
            .copied()
            .zip(self.next_prob[r].iter().copied())
    }
    /// Entry range of `(s, a)` in the flat transition arrays (see [`Mdp::transition_arrays`]).
    pub fn row_range(&self, s: usize, a: usize) -> std::ops::Range<usize> {
        let i = s * self.n_actions + a;
        self.row_start[i]..self.row_start[i + 1]
    }
    /// Flat transition arrays: next states, probabilities, and each entry's slot in the
    /// state-to-state pattern of P_pi.
    pub fn transition_arrays(&self) -> (&[usize], &[f64], &[usize]) {
        (&self.next_state, &self.next_prob, &self.entry_slot)
    }
    /// CSR pattern `(row_start, cols)` of the state-to-state matrix P_pi(s, s').
    pub fn policy_pattern(&self) -> (&[usize], &[usize]) {
        (&self.pattern_start, &self.pattern_cols)
    }
    /// The transpose of [`Mdp::policy_pattern`]: `(col_start, rows, slot)`, where entry `e` of
    /// column `c` comes from row `rows[e]` and holds the value at `slot[e]` of the pattern.
    pub fn policy_pattern_transpose(&self) -> (&[usize], &[usize], &[usize]) {
        (
            &self.pattern_t_start,
            &self.pattern_t_rows,
            &self.pattern_t_slot,
        )
    }
    /// The pattern of P_pi by diagonals, when it lies on few (see [`Diagonals`]).
    pub fn policy_diagonals(&self) -> Option<&Diagonals> {
        self.diagonals.as_ref()
    }
    /// Number of stored transition entries.
    pub fn n_transitions(&self) -> usize {
        self.next_state.len()
    }
    /// All `(s, a, s', p)` entries in canonical order.
    pub fn transition_list(&self) -> Vec<(usize, usize, usize, f64)> {
        let mut out = Vec::with_capacity(self.next_state.len());
        for s in 0..self.n_states {
            for a in 0..self.n_actions {
                for (n, p) in self.transitions(s, a) {
                    out.push((s, a, n, p));
                }
            }
        }
        out
    }
    /// Reward table r(s, a) = <w, phi(s, a)>, flattened `[S * A]`.
    pub fn reward(&self, w: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_states * self.n_actions];
        self.for_each_reward(w, |s, a, r| out[s * self.n_actions + a] = r);
        out
    }
    /// r(s, a) = <w, phi(s, a)> handed to `f(s, a, r)` for every pair (0 on unavailable
    /// pairs), with one dot product per state when the features depend on the state only.
    pub fn for_each_reward(&self, w: &[f64], mut f: impl FnMut(usize, usize, f64)) {
        assert_eq!(
            w.len(),
            self.n_features(),
            "weight vector length must equal the feature count"
        );
        let d = w.len();
        let dot = |phi: &[f64]| -> f64 { phi.iter().zip(w).map(|(x, y)| x * y).sum() };
        if let Some(phi) = &self.state_features {
            let flat = phi.as_slice().expect("state features are standard layout");
            for (s, row) in flat.chunks_exact(d).enumerate() {
                let r = dot(row);
                for a in 0..self.n_actions {
                    f(s, a, if self.is_available(s, a) { r } else { 0.0 });
                }
            }
            return;
        }
        let flat = self
            .features
            .as_slice()
            .expect("features are standard layout");
        for (i, row) in flat.chunks_exact(d).enumerate() {
            f(i / self.n_actions, i % self.n_actions, dot(row));
        }
    }
    /// The same MDP with another start distribution.
    pub fn with_start(&self, start: Vec<f64>) -> Result<Mdp, MdpError> {
        self.rebuild(self.transition_list(), start)
    }
    /// The same MDP where, with probability `slip`, the move made is that of a uniformly random
    /// available action instead of the chosen one (the paper's stochastic transitions):
    /// T'(.|s,a) = (1 - slip) T(.|s,a) + slip * mean over available a' of T(.|s,a').
    /// A slip outside [0, 1] (or NaN) is an error.
    pub fn with_slip(&self, slip: f64) -> Result<Mdp, MdpError> {
        if !(0.0..=1.0).contains(&slip) {
            return Err(MdpError::Slip { slip });
        }
        let mut entries = Vec::new();
        for s in 0..self.n_states {
            let avail: Vec<usize> = self.available_actions(s).collect();
            let share = slip / avail.len() as f64;
            for &a in &avail {
                for (n, p) in self.transitions(s, a) {
                    entries.push((s, a, n, (1.0 - slip) * p));
                }
                for &b in &avail {
                    for (n, p) in self.transitions(s, b) {
                        entries.push((s, a, n, share * p));
                    }
                }
            }
        }
        self.rebuild(entries, self.start.clone())
    }
    fn rebuild(
        &self,
        transitions: Vec<(usize, usize, usize, f64)>,
        start: Vec<f64>,
    ) -> Result<Mdp, MdpError> {
        MdpBuilder {
            n_states: self.n_states,
            n_actions: self.n_actions,
            gamma: self.gamma,
            features: self.features.clone(),
            transitions,
            start,
        }
        .build()
    }
}

fn state_only_features(
    features: &Array3<f64>,
    row_start: &[usize],
    n_a: usize,
) -> Option<Array2<f64>> {
    let (n_s, _, d) = features.dim();
    let mut out = Array2::zeros((n_s, d));
    for s in 0..n_s {
        let mut first: Option<usize> = None;
        for a in 0..n_a {
            if row_start[s * n_a + a] == row_start[s * n_a + a + 1] {
                continue;
            }
            match first {
                None => {
                    first = Some(a);
                    out.row_mut(s)
                        .assign(&features.slice(ndarray::s![s, a, ..]));
                }
                Some(f) => {
                    if features.slice(ndarray::s![s, a, ..])
                        != features.slice(ndarray::s![s, f, ..])
                    {
                        return None;
                    }
                }
            }
        }
    }
    Some(out)
}

/// A demonstration or sampled trajectory: `(state, action)` pairs from t = 0.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Trajectory {
    pub steps: Vec<(usize, usize)>,
}

impl Trajectory {
    pub fn start_state(&self) -> Option<usize> {
        self.steps.first().map(|&(s, _)| s)
    }
    pub fn len(&self) -> usize {
        self.steps.len()
    }
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_state(transitions: Vec<(usize, usize, usize, f64)>) -> Result<Mdp, MdpError> {
        MdpBuilder {
            n_states: 2,
            n_actions: 2,
            gamma: 0.9,
            features: Array3::from_elem((2, 2, 1), 1.0),
            transitions,
            start: vec![1.0, 0.0],
        }
        .build()
    }

    #[test]
    fn rejects_rows_not_summing_to_one_and_stateless_actions() {
        assert!(matches!(
            two_state(vec![(0, 0, 1, 0.5), (1, 0, 0, 1.0)]),
            Err(MdpError::RowSum { .. })
        ));
        assert!(matches!(
            two_state(vec![(0, 0, 1, 1.0)]),
            Err(MdpError::NoAction { state: 1 })
        ));
        assert!(matches!(
            two_state(vec![(0, 0, 2, 1.0)]),
            Err(MdpError::TransitionIndex { .. })
        ));
    }

    #[test]
    fn merges_duplicates_and_marks_unavailable() {
        let m = two_state(vec![(0, 0, 1, 0.25), (0, 0, 1, 0.75), (1, 1, 0, 1.0)]).unwrap();
        assert_eq!(m.transitions(0, 0).collect::<Vec<_>>(), vec![(1, 1.0)]);
        assert!(!m.is_available(0, 1));
        assert_eq!(m.features()[[0, 1, 0]], 0.0);
        assert_eq!(m.available_actions(1).collect::<Vec<_>>(), vec![1]);
    }

    #[test]
    fn slip_keeps_rows_stochastic() {
        let m = two_state(vec![(0, 0, 1, 1.0), (0, 1, 0, 1.0), (1, 0, 0, 1.0)]).unwrap();
        let s = m.with_slip(0.2).unwrap();
        let t: Vec<_> = s.transitions(0, 0).collect();
        assert_eq!(t.len(), 2);
        assert!((t[0].1 - 0.1).abs() < 1e-12 && (t[1].1 - 0.9).abs() < 1e-12);
    }
}
