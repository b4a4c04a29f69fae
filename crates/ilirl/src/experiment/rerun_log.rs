//! Experiment results to Rerun recordings: hands `ilirl_record` plain data (the task, histories,
//! curves) under an entity prefix per experiment.

use super::run::{Experiment, ExperimentResult};
use super::summary::ExperimentSummary;
use ilirl_core::teach::Strategy;
use ilirl_record::{ExperimentRecord, Recorder, StrategyRecord};

/// The entity prefix and tab label of an experiment: `grid1`, `grid3-sub10`, `grid3-mc`...
pub fn prefix_and_label(e: &Experiment) -> (String, String) {
    let mut prefix = e.env.name().to_string();
    let mut label = match &e.env_file {
        Some(path) => format!("MDP file {}", path.display()),
        None => e.env.label().to_string(),
    };
    if e.variant.suboptimal > 0.0 {
        prefix.push_str(&format!("-sub{:.0}", e.variant.suboptimal * 100.0));
        label.push_str(&format!(
            ", {:.0}% random actions",
            e.variant.suboptimal * 100.0
        ));
    }
    if e.variant.slip > 0.0 || e.train.estimate != ilirl_core::teach::FeatureEstimate::Exact {
        prefix.push_str("-mc");
        label.push_str(&format!(
            ", Monte-Carlo, {:.0}% random moves",
            e.variant.slip * 100.0
        ));
    }
    (prefix, label)
}

/// The blueprint entry of an experiment: `(prefix, label, strategies, curricula)`.
pub fn layout_entry(
    e: &Experiment,
    prefix: String,
    label: String,
) -> (String, String, Vec<String>, Vec<String>) {
    (
        prefix,
        label,
        e.strategies.iter().map(Strategy::name).collect(),
        curriculum_names(&e.strategies),
    )
}

/// Teachers' curricula to draw: each teacher strategy's order of seed 0 (the deterministic
/// teachers give every seed the same order; the random teacher's differs per seed).
pub fn curriculum_names(strategies: &[Strategy]) -> Vec<String> {
    strategies
        .iter()
        .filter(|s| matches!(s, Strategy::Teacher(_)))
        .map(Strategy::name)
        .collect()
}

/// Each teacher strategy's order of the demonstrations in seed 0's run.
pub fn teacher_orders(result: &ExperimentResult) -> Vec<(String, Vec<usize>)> {
    result
        .runs
        .iter()
        .filter(|r| matches!(r.strategy, Strategy::Teacher(_)))
        .filter_map(|r| {
            r.histories.first().map(|h| {
                (
                    r.strategy.name(),
                    h.taken.iter().flatten().copied().collect(),
                )
            })
        })
        .collect()
}

/// Log one experiment under `prefix`.
pub fn record_experiment(
    recorder: &Recorder,
    prefix: &str,
    label: &str,
    result: &ExperimentResult,
    summary: &ExperimentSummary,
) -> anyhow::Result<()> {
    let strategies = result
        .runs
        .iter()
        .zip(&summary.strategies)
        .map(|(runs, s)| StrategyRecord {
            name: s.strategy.clone(),
            histories: &runs.histories,
            feature_mean: &s.feature_error_curve_mean,
            feature_std: &s.feature_error_curve_std,
            reward_mean: &s.reward_error_curve_mean,
            reward_std: &s.reward_error_curve_std,
            self_paced: matches!(runs.strategy, Strategy::SelfPaced { .. }),
            baseline_feature_mean: s.baseline_feature_error_mean,
        })
        .collect();
    let curricula = teacher_orders(result);
    recorder.log_experiment(&ExperimentRecord {
        prefix: prefix.to_string(),
        label: label.to_string(),
        task: &result.task,
        strategies,
        curricula,
        state_labels: (result.experiment.env == ilirl_core::env::EnvName::Hanoi).then(|| {
            (0..ilirl_core::mdp::hanoi::N_STATES)
                .map(|s| {
                    let rods = ilirl_core::mdp::hanoi::rods_of(s);
                    format!("rods of disks 1-4 (smallest first): {rods:?}")
                })
                .collect()
        }),
    })
}
