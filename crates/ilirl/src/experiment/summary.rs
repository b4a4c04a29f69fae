//! The summary of experiments: per strategy, final errors (mean, std, per seed), mean and std
//! curves, and the paired test against the strategy's baseline. Serialised as the summary JSON
//! whose schema the README documents.

use serde::Serialize;

use super::run::{Experiment, ExperimentResult, StrategyRuns};
use ilirl_core::stats::{PairedTest, mean_std, paired_t_test};
use ilirl_core::teach::{FeatureEstimate, Strategy};

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub ilirl_version: &'static str,
    pub seed: u64,
    pub seeds: usize,
    pub experiments: Vec<ExperimentSummary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ExperimentSummary {
    /// `grid1`, `grid2`, `grid3` or `hanoi`.
    pub env: String,
    /// Fraction of random actions in the demonstrations.
    pub suboptimal: f64,
    /// Probability of a random transition.
    pub slip: f64,
    /// Monte-Carlo rollouts of the learner's feature expectation, or null when exact.
    pub mc_rollouts: Option<usize>,
    /// `minibatch` or `global`: where the learner's mu_pi_wt is taken from.
    pub learner_start: &'static str,
    pub n_demos: usize,
    pub horizon: usize,
    pub strategies: Vec<StrategySummary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct StrategySummary {
    pub strategy: String,
    /// The strategy this one is tested against (null for a baseline, or if it was not run).
    pub baseline: Option<String>,
    /// Learning steps taken, mean over seeds (SPIRL may finish the pool early).
    pub steps_mean: f64,
    pub final_feature_error_mean: f64,
    pub final_feature_error_std: f64,
    pub final_reward_error_mean: f64,
    pub final_reward_error_std: f64,
    /// The paired baseline's mean final feature error (for SPIRL: batch after as many steps).
    pub baseline_feature_error_mean: Option<f64>,
    /// Two-sided paired t-test of the final feature error against the baseline.
    pub p_value: Option<f64>,
    pub feature_test: Option<PairedTest>,
    pub reward_test: Option<PairedTest>,
    /// Mean and std over seeds at steps 0..=T (a run that ended early holds its last value).
    pub feature_error_curve_mean: Vec<f64>,
    pub feature_error_curve_std: Vec<f64>,
    pub reward_error_curve_mean: Vec<f64>,
    pub reward_error_curve_std: Vec<f64>,
    /// Final errors per seed index.
    pub final_feature_errors: Vec<f64>,
    pub final_reward_errors: Vec<f64>,
}

/// Curves of all seeds padded to a common length with each run's last value.
pub fn padded_curves(curves: &[&[f64]]) -> Vec<Vec<f64>> {
    let len = curves.iter().map(|c| c.len()).max().unwrap_or(0);
    curves
        .iter()
        .map(|c| {
            let last = c.last().copied().unwrap_or(f64::NAN);
            (0..len)
                .map(|t| c.get(t).copied().unwrap_or(last))
                .collect()
        })
        .collect()
}

fn curve_stats(curves: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let len = curves.first().map_or(0, Vec::len);
    (0..len)
        .map(|t| {
            let col: Vec<f64> = curves.iter().map(|c| c[t]).collect();
            mean_std(&col)
        })
        .unzip()
}

fn runs_of(runs: &[StrategyRuns], strategy: Strategy) -> Option<&StrategyRuns> {
    runs.iter().find(|r| r.strategy == strategy)
}

fn finals(all: &[StrategyRuns], strategy: Strategy) -> Option<(Vec<f64>, Vec<f64>)> {
    let runs = runs_of(all, strategy)?;
    let fe = runs
        .histories
        .iter()
        .map(|h| *h.feature_error.last().expect("a history has a final error"))
        .collect();
    let re = runs
        .histories
        .iter()
        .map(|h| *h.reward_error.last().expect("a history has a final error"))
        .collect();
    Some((fe, re))
}

/// The baseline's errors to pair with `strategy`'s final errors. For the self-paced learner it
/// is the batch learner after the same number of steps as the self-paced run of the same seed
/// (SPIRL may use up the pool in fewer steps than the pool has demonstrations).
fn baseline_finals(all: &[StrategyRuns], strategy: Strategy) -> Option<(Vec<f64>, Vec<f64>)> {
    let baseline = strategy.baseline();
    if baseline == strategy {
        return None;
    }
    if let Strategy::SelfPaced { .. } = strategy {
        let own = runs_of(all, strategy)?;
        let base = runs_of(all, baseline)?;
        let at = |curve: &[f64], t: usize| curve[t.min(curve.len() - 1)];
        let pairs = own.histories.iter().zip(&base.histories);
        let fe = pairs
            .clone()
            .map(|(h, b)| at(&b.feature_error, h.taken.len()))
            .collect();
        let re = pairs
            .map(|(h, b)| at(&b.reward_error, h.taken.len()))
            .collect();
        return Some((fe, re));
    }
    finals(all, baseline)
}

pub fn summarise(result: &ExperimentResult) -> ExperimentSummary {
    summarise_runs(
        &result.experiment,
        &result.runs,
        result.task.n_demos(),
        result.task.horizon,
    )
}

/// The summary of `experiment`'s `runs` on a task of `n_demos` demonstrations and `horizon`
/// (for a join of shards, whose task need not be rebuilt).
pub fn summarise_runs(
    e: &Experiment,
    all: &[StrategyRuns],
    n_demos: usize,
    horizon: usize,
) -> ExperimentSummary {
    let strategies = all
        .iter()
        .map(|runs| {
            let (fe, re) = finals(all, runs.strategy).expect("the strategy was run");
            let baseline = runs.strategy.baseline();
            let base = baseline_finals(all, runs.strategy);
            let feature_test = base.as_ref().and_then(|(bf, _)| paired_t_test(&fe, bf));
            let reward_test = base.as_ref().and_then(|(_, br)| paired_t_test(&re, br));
            let f_curves = padded_curves(
                &runs
                    .histories
                    .iter()
                    .map(|h| h.feature_error.as_slice())
                    .collect::<Vec<_>>(),
            );
            let r_curves = padded_curves(
                &runs
                    .histories
                    .iter()
                    .map(|h| h.reward_error.as_slice())
                    .collect::<Vec<_>>(),
            );
            let (f_mean, f_std) = curve_stats(&f_curves);
            let (r_mean, r_std) = curve_stats(&r_curves);
            let (fm, fs) = mean_std(&fe);
            let (rm, rs) = mean_std(&re);
            let steps: Vec<f64> = runs
                .histories
                .iter()
                .map(|h| h.taken.len() as f64)
                .collect();
            StrategySummary {
                strategy: runs.strategy.name(),
                baseline: base.as_ref().map(|_| baseline.name()),
                baseline_feature_error_mean: base.as_ref().map(|(bf, _)| mean_std(bf).0),
                steps_mean: mean_std(&steps).0,
                final_feature_error_mean: fm,
                final_feature_error_std: fs,
                final_reward_error_mean: rm,
                final_reward_error_std: rs,
                p_value: feature_test.map(|t| t.p_value),
                feature_test,
                reward_test,
                feature_error_curve_mean: f_mean,
                feature_error_curve_std: f_std,
                reward_error_curve_mean: r_mean,
                reward_error_curve_std: r_std,
                final_feature_errors: fe,
                final_reward_errors: re,
            }
        })
        .collect();
    ExperimentSummary {
        env: e.env_label(),
        suboptimal: e.variant.suboptimal,
        slip: e.variant.slip,
        mc_rollouts: match e.train.estimate {
            FeatureEstimate::Exact => None,
            FeatureEstimate::MonteCarlo { rollouts } => Some(rollouts),
        },
        learner_start: e.train.learner_start.name(),
        n_demos,
        horizon,
        strategies,
    }
}
