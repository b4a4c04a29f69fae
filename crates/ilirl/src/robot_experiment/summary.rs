//! What a robot run found, as plain data: the summary `ilirl robot --summary` writes (the
//! recordings, the GMM, the MDP, every strategy's final errors, the rollout outcomes and the
//! experiment's curves), and Figure 7's expected reward of the learner's trajectories.

use serde::Serialize;

use crate::experiment::summary::ExperimentSummary;

use super::pipeline::{RobotParams, RobotRun};
use super::rollouts::RolloutCounts;

/// The summary of a robot run. No wall-clock figures: the same seed gives the same summary, bit
/// for bit (the timings are printed to stderr instead).
///
/// Fields are in alphabetical order, the order of the JSON's keys (also within the nested
/// summaries, see [`sorted_keys`]).
#[derive(Debug, Clone, Serialize)]
pub struct RobotSummary<'a> {
    /// Adjacent (unordered, distinct) state pairs of the MDP.
    pub adjacent_pairs: usize,
    #[serde(serialize_with = "sorted_keys")]
    pub experiment: &'a ExperimentSummary,
    pub final_errors: Vec<FinalErrors>,
    pub gmm: GmmSummary,
    pub goal_state: usize,
    pub horizon: usize,
    pub ilirl_version: &'static str,
    /// The MCAP recording learned from.
    pub recordings: String,
    #[serde(serialize_with = "sorted_keys")]
    pub rollouts: &'a [RolloutCounts],
    /// Run seed.
    pub seed: u64,
    /// Learner initialisations per strategy.
    pub seeds: usize,
    /// The simulated demonstrator's outcomes (`None` for a user's recording).
    pub simulated: Option<SimulatedSummary>,
    /// Log-overlap threshold of adjacency.
    pub threshold: f64,
}

/// The simulated demonstrator's outcome counts.
#[derive(Debug, Clone, Serialize)]
pub struct SimulatedSummary {
    pub ball_in_cup: usize,
    pub demonstrations: usize,
    pub dropped_in_transit: usize,
    pub max_transit_tilt_deg: f64,
    pub out_of_joint_limits: usize,
}

/// The Gaussian mixture over the joint states.
#[derive(Debug, Clone, Serialize)]
pub struct GmmSummary {
    pub components: usize,
    pub fit_samples: usize,
    pub log_likelihood: f64,
    pub reg_covariance: f64,
    pub restarts: usize,
    pub restarts_failed: usize,
}

/// One strategy's final errors over the seeds, and its test against the baseline.
#[derive(Debug, Clone, Serialize)]
pub struct FinalErrors {
    pub baseline: Option<String>,
    pub feature_error_mean: f64,
    pub feature_error_std: f64,
    pub p_value: Option<f64>,
    pub reward_error_mean: f64,
    pub reward_error_std: f64,
    pub strategy: String,
}

impl<'a> RobotSummary<'a> {
    /// The summary of `run` (made with `params`) and its rollouts' outcome counts.
    pub fn new(params: &RobotParams, run: &'a RobotRun, rollouts: &'a [RolloutCounts]) -> Self {
        let d = &run.discretisation;
        Self {
            adjacent_pairs: run.robot.adjacent_pairs,
            experiment: &run.summary,
            final_errors: final_errors(&run.summary),
            gmm: GmmSummary {
                components: d.n_states(),
                fit_samples: d.fit_samples,
                log_likelihood: d.log_likelihood,
                reg_covariance: d.reg_covariance,
                restarts: d.restarts_tried,
                restarts_failed: d.restarts_failed,
            },
            goal_state: d.goal,
            horizon: run.robot.task.horizon,
            ilirl_version: env!("CARGO_PKG_VERSION"),
            recordings: run.recording_path.display().to_string(),
            rollouts,
            seed: params.seed,
            seeds: params.seeds,
            simulated: run.simulated.as_ref().map(|c| SimulatedSummary {
                ball_in_cup: c.in_cup,
                demonstrations: c.demonstrations,
                dropped_in_transit: c.dropped_in_transit,
                max_transit_tilt_deg: c.max_transit_tilt_deg,
                out_of_joint_limits: c.out_of_limits,
            }),
            threshold: d.threshold,
        }
    }
}

/// Every strategy's final errors and test, from the experiment's summary.
pub fn final_errors(summary: &ExperimentSummary) -> Vec<FinalErrors> {
    summary
        .strategies
        .iter()
        .map(|s| FinalErrors {
            baseline: s.baseline.clone(),
            feature_error_mean: s.final_feature_error_mean,
            feature_error_std: s.final_feature_error_std,
            p_value: s.p_value,
            reward_error_mean: s.final_reward_error_mean,
            reward_error_std: s.final_reward_error_std,
            strategy: s.strategy.clone(),
        })
        .collect()
}

/// The robot summary JSON of a sharded run, joined from its parts (any order): the GMM, the
/// MDP and the rollouts from the part holding seed index 0, the experiment's statistics over
/// every seed. Byte-identical to the unsharded run's summary (its keys are sorted at every
/// depth, as a `serde_json::Value` writes them). Returns the experiment summary and the bytes.
pub fn join(
    f: &crate::experiment::shard::Fingerprint,
    parts: Vec<crate::experiment::shard::Part>,
) -> anyhow::Result<(ExperimentSummary, Vec<u8>)> {
    use crate::experiment::shard;
    let Some(first) = parts
        .iter()
        .find(|p| p.seed_range[0] == 0 && p.seed_range[1] > 0)
    else {
        anyhow::bail!("no part holds seed index 0");
    };
    let Some(robot) = first.robot.clone() else {
        anyhow::bail!("the part of shard {} has no robot run", first.shard);
    };
    let [params] = f.experiments.as_slice() else {
        anyhow::bail!(
            "a robot part holds {} experiments, not one",
            f.experiments.len()
        );
    };
    let experiment = params
        .to_params(f)?
        .check_for(crate::experiment::EnvName::Robot)?;
    let Some(histories) = shard::histories(f, parts).into_iter().next() else {
        anyhow::bail!("a robot part holds no experiment");
    };
    let runs: Vec<_> = experiment
        .strategies
        .iter()
        .zip(histories)
        .map(
            |(&strategy, histories)| crate::experiment::run::StrategyRuns {
                strategy,
                histories,
            },
        )
        .collect();
    let summary = crate::experiment::summary::summarise_runs(
        &experiment,
        &runs,
        robot.n_demos,
        robot.horizon,
    );
    let mut doc = robot.summary;
    let Some(map) = doc.as_object_mut() else {
        anyhow::bail!("the robot part's summary is not a JSON object");
    };
    map.insert("experiment".into(), serde_json::to_value(&summary)?);
    map.insert(
        "final_errors".into(),
        serde_json::to_value(final_errors(&summary))?,
    );
    let bytes = serde_json::to_vec_pretty(&doc)?;
    Ok((summary, bytes))
}

/// Serialise `value` with its object keys in alphabetical order at every depth, as the
/// summary has always been written (through a `serde_json::Value`, whose maps are sorted), for
/// the types whose fields are declared in reading order.
fn sorted_keys<T: Serialize, S: serde::Serializer>(value: &T, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(value)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}

/// Figure 7's expected reward of the learner's trajectories, per strategy:
/// `<w*, mu_pi_w> = <w*, mu*> - ` the expected-reward error, mean over seeds.
#[derive(Debug, Clone)]
pub struct ExpectedReward {
    /// `<w*, mu*>`: the demonstrations' expected reward (the curves' ceiling).
    pub demonstrations: f64,
    /// `(strategy, expected reward after each step)`, in the summary's strategy order.
    pub curves: Vec<(String, Vec<f64>)>,
}

/// Figure 7's expected reward of `run`.
pub fn expected_reward(run: &RobotRun) -> ExpectedReward {
    let task = &run.robot.task;
    let demonstrations: f64 = task
        .true_weights
        .iter()
        .zip(&task.expert_features)
        .map(|(w, m)| w * m)
        .sum();
    let curves = run
        .summary
        .strategies
        .iter()
        .map(|s| {
            (
                s.strategy.clone(),
                s.reward_error_curve_mean
                    .iter()
                    .map(|e| demonstrations - e)
                    .collect(),
            )
        })
        .collect();
    ExpectedReward {
        demonstrations,
        curves,
    }
}
