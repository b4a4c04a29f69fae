//! The paper's claims as data: for one cell of a sweep, each claim's paired test over the
//! learner seeds (mean difference, ratio to the baseline, 95% CI, p); over the whole sweep,
//! Holm's step-down correction; a claim *holds* in a cell when the difference has the claimed
//! sign and its Holm-corrected p is below 0.05.
//!
//! The claims (each only where its strategies were run):
//! - `r-cirl < random`, `p-cirl < random`: the curricula beat the random teacher (final
//!   feature-expectation error, paired by seed);
//! - `spirl-L < batch (same steps)`: SPIRL beats the batch learner after as many steps as the
//!   SPIRL run took (the paired baseline of the summaries), and `spirl-L < batch (end)`:
//!   after the whole pool;
//! - `anti-r worst`: anti-R has the highest mean of the teachers run, and is significantly
//!   worse than the runner-up;
//! - `anti-r > random`, `anti-p > random`: the anticurricula lose to the random teacher.

use serde::Serialize;

use super::run::ExperimentResult;
use super::summary::ExperimentSummary;
use ilirl_core::stats::{PairedTest, paired_t_test};
use ilirl_core::teach::{Strategy, Teacher};
pub use ilirl_record::atlas::Verdict;

/// Significance level of "holds", after Holm's correction over the sweep.
pub const ALPHA: f64 = 0.05;

/// One claim in one cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// The claim's name (`r-cirl < random`, ...).
    #[serde(skip)]
    pub name: String,
    /// Mean over seeds of (claimed-better - baseline) final feature error; the claim says it
    /// is negative (for `worst` and `>` claims: the claimed-worse minus the other, positive).
    pub mean_diff: f64,
    /// Mean final error of the claimed-better (or claimed-worse) strategy over the other's.
    pub ratio: f64,
    /// 95% confidence interval of `mean_diff`.
    pub ci: [f64; 2],
    /// Two-sided paired t-test.
    pub p: f64,
    /// `p` after Holm's correction over every claim of the sweep.
    pub p_holm: f64,
    /// Claimed sign and `p_holm < 0.05`.
    pub holds: bool,
    /// The claimed direction: -1 (lower) or +1 (higher).
    #[serde(skip)]
    pub direction: f64,
}

impl Claim {
    /// Holds, significant the other way (Holm-corrected p < [`ALPHA`]), or neither.
    pub fn verdict(&self) -> Verdict {
        if self.holds {
            Verdict::Holds
        } else if self.p_holm < ALPHA {
            Verdict::Opposite
        } else {
            Verdict::Inconclusive
        }
    }
}

fn claim(name: String, test: PairedTest, mean_a: f64, mean_b: f64, direction: f64) -> Claim {
    Claim {
        name,
        mean_diff: test.mean_diff,
        ratio: mean_a / mean_b,
        ci: [test.ci95_low, test.ci95_high],
        p: test.p_value,
        p_holm: test.p_value,
        holds: false,
        direction,
    }
}

fn finals(result: &ExperimentResult, s: Strategy) -> Option<Vec<f64>> {
    let runs = result.runs_of(s)?;
    runs.histories
        .iter()
        .map(|h| h.feature_error.last().copied())
        .collect()
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// `a` against `b` (final feature errors, paired by seed).
fn compare(
    result: &ExperimentResult,
    name: String,
    a: Strategy,
    b: Strategy,
    direction: f64,
) -> Option<Claim> {
    let (fa, fb) = (finals(result, a)?, finals(result, b)?);
    let test = paired_t_test(&fa, &fb)?;
    Some(claim(name, test, mean(&fa), mean(&fb), direction))
}

/// The claims of one cell (uncorrected: `p_holm` = `p` until [`holm`]).
pub fn cell_claims(result: &ExperimentResult, summary: &ExperimentSummary) -> Vec<Claim> {
    let random = Strategy::Teacher(Teacher::Random);
    let mut out = Vec::new();
    for (t, name) in [
        (Teacher::Reward, "r-cirl < random"),
        (Teacher::Probability, "p-cirl < random"),
    ] {
        out.extend(compare(
            result,
            name.into(),
            Strategy::Teacher(t),
            random,
            -1.0,
        ));
    }
    for s in &result.experiment.strategies {
        let Strategy::SelfPaced { .. } = s else {
            continue;
        };
        let n = s.name();
        if let Some(st) = summary.strategies.iter().find(|x| x.strategy == n)
            && let (Some(test), Some(base)) = (st.feature_test, st.baseline_feature_error_mean)
        {
            out.push(claim(
                format!("{n} < batch (same steps)"),
                test,
                st.final_feature_error_mean,
                base,
                -1.0,
            ));
        }
        out.extend(compare(
            result,
            format!("{n} < batch (end)"),
            *s,
            Strategy::Batch,
            -1.0,
        ));
    }
    // anti-r worst: the highest mean of the teachers run, significantly above the runner-up.
    let teachers: Vec<(Strategy, f64)> = result
        .experiment
        .strategies
        .iter()
        .filter(|s| matches!(s, Strategy::Teacher(_)))
        .filter_map(|&s| finals(result, s).map(|f| (s, mean(&f))))
        .collect();
    let anti_r = Strategy::Teacher(Teacher::AntiReward);
    if teachers.len() >= 2 && teachers.iter().any(|(s, _)| *s == anti_r) {
        let runner_up = teachers
            .iter()
            .filter(|(s, _)| *s != anti_r)
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(s, _)| *s);
        if let Some(r) = runner_up {
            out.extend(compare(result, "anti-r worst".into(), anti_r, r, 1.0));
        }
    }
    for (t, name) in [
        (Teacher::AntiReward, "anti-r > random"),
        (Teacher::AntiProbability, "anti-p > random"),
    ] {
        out.extend(compare(
            result,
            name.into(),
            Strategy::Teacher(t),
            random,
            1.0,
        ));
    }
    out
}

/// Holm's step-down correction over every claim of every cell, in place; then `holds`.
/// Ties in p keep their order (cells in sweep order, claims in cell order).
pub fn holm(cells: &mut [Vec<Claim>]) {
    let mut all: Vec<(usize, usize, f64)> = cells
        .iter()
        .enumerate()
        .flat_map(|(c, claims)| claims.iter().enumerate().map(move |(k, x)| (c, k, x.p)))
        .collect();
    all.sort_by(|a, b| a.2.total_cmp(&b.2));
    let m = all.len();
    let mut running = 0.0_f64;
    for (rank, &(c, k, p)) in all.iter().enumerate() {
        let adjusted = ((m - rank) as f64 * p).min(1.0);
        running = running.max(adjusted);
        let x = &mut cells[c][k];
        x.p_holm = if p.is_nan() { f64::NAN } else { running };
    }
    for x in cells.iter_mut().flatten() {
        x.holds = x.mean_diff * x.direction > 0.0 && x.p_holm < ALPHA;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_p(p: f64) -> Claim {
        Claim {
            name: String::new(),
            mean_diff: -1.0,
            ratio: 0.5,
            ci: [-2.0, -0.5],
            p,
            p_holm: p,
            holds: false,
            direction: -1.0,
        }
    }

    #[test]
    fn holm_steps_down_and_stays_monotone() {
        // m = 4: 0.01 * 4 = 0.04, 0.02 * 3 = 0.06, 0.03 * 2 = 0.06, 0.5 * 1 = 0.5.
        let mut cells = vec![
            vec![with_p(0.03), with_p(0.01)],
            vec![with_p(0.5), with_p(0.02)],
        ];
        holm(&mut cells);
        let got: Vec<f64> = cells.iter().flatten().map(|c| c.p_holm).collect();
        let want = [0.06, 0.04, 0.5, 0.06];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-15, "{got:?}");
        }
        let holds: Vec<bool> = cells.iter().flatten().map(|c| c.holds).collect();
        assert_eq!(holds, [false, true, false, false]);
    }

    #[test]
    fn a_claim_in_the_wrong_direction_does_not_hold() {
        let mut c = with_p(1e-9);
        c.mean_diff = 1.0;
        let mut cells = vec![vec![c]];
        holm(&mut cells);
        assert!(!cells[0][0].holds);
    }
}
