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
            final_errors: run
                .summary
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
                .collect(),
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
