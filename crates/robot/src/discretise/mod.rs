//! Discretising the robot's joint space into the MDP's states (paper, Appendix "Robotics
//! Experiment"): a Gaussian mixture is fitted to every recorded joint state (exploration and
//! demonstrations); the integral of the product of two component densities gives the
//! adjacency (threshold: the lowest value between the states of two consecutive recorded
//! samples) and, towards the goal state, the expert's reward.
//!
//! Owns: the GMM fit (linfa, own independent seeded restarts, regularisation escalation),
//! Gaussian overlaps, adjacency, goal, reward weights and per-episode state sequences. Returns
//! plain data; building the `Mdp` from it is `mdp/`'s job.
//! Must not import: rapier, rerun, `sim`, `io`, `experiment`, `cli`. No I/O, no clock (callers
//! time restarts through the [`discretise_observed`] callback).

mod gmm;
mod graph;
mod linalg;

use std::collections::BTreeSet;

pub use gmm::{MAX_REG_ESCALATIONS, REG_ESCALATION_FACTOR};
pub use graph::{log_gaussian_overlap, reward_weights};
pub use linalg::{DIM, Mat7};

/// Largest |joint position| (rad) the discretiser accepts: 16 turns, far past any real
/// joint's range. Larger values are damaged data, and squared distances between them can
/// overflow to infinity inside linfa's k-means++ initialisation (a panic in its sampler).
pub const MAX_ABS_JOINT_RAD: f64 = 100.0;

/// One recorded episode in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// Caller's identifier, quoted in errors.
    pub id: u32,
    /// `true` for a kinesthetic demonstration of the task, `false` for exploration.
    pub demonstration: bool,
    /// Whether the ball ended up in the cup (only meaningful for demonstrations).
    pub reached_goal: bool,
    /// Joint positions in rad, in time order.
    pub states: Vec<[f64; DIM]>,
}

/// Parameters of [`discretise`]. Checked on entry; see [`Default`] for the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretiseParams {
    /// Number of mixture components = MDP states (default 40, as in the paper). >= 1.
    pub components: usize,
    /// Independent GMM restarts per regularisation level; the best mean log-likelihood is kept
    /// (default 4). >= 1.
    pub restarts: usize,
    /// Added to every covariance diagonal in each M-step, in rad^2 (default 1e-4, i.e. a 0.01 rad
    /// floor on the standard deviation). > 0: the spoon-horizontal constraint makes the data
    /// nearly rank-deficient, and a zero floor could not be escalated.
    pub reg_covariance: f64,
    /// EM iteration cap per restart (default 300). linfa reports a restart that has not
    /// converged by then as failed. >= 1.
    pub max_iterations: u64,
    /// EM stops when the mean log-likelihood per sample changes by less than this (default
    /// 1e-3, linfa's default). > 0.
    pub tolerance: f64,
    /// Stride for the fit: every `subsample`-th sample of all episodes concatenated (in input
    /// order) is used to fit the mixture (default 1 = all). Assignment, the threshold, the goal
    /// and the sequences always use every sample. >= 1. At 20,000 samples a fit takes seconds,
    /// so this is only needed for much larger recordings.
    pub subsample: usize,
    /// Sharpness of the reward softmax (see [`reward_weights`]): the goal's weight is about
    /// `exp(reward_sharpness)` times the median state's (default 6, i.e. ~400x; see the figures
    /// in `discretise_timing`). >= 0, finite.
    pub reward_sharpness: f64,
    /// Which state is the goal (default [`GoalChoice::Last`], the demonstrations' last states).
    pub goal: GoalChoice,
}

/// How the goal state is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum GoalChoice {
    /// The most common state of the successful demonstrations' last samples (lowest index on a
    /// tie).
    #[default]
    Last,
    /// This mixture component (from 0, below `components`).
    State(usize),
    /// The component this joint configuration (rad) is assigned to.
    Joints([f64; DIM]),
}

impl Default for DiscretiseParams {
    fn default() -> Self {
        DiscretiseParams {
            components: 40,
            restarts: 4,
            reg_covariance: 1e-4,
            max_iterations: 300,
            tolerance: 1e-3,
            subsample: 1,
            reward_sharpness: 6.0,
            goal: GoalChoice::Last,
        }
    }
}

impl DiscretiseParams {
    /// Checks every field; the error names the field and its value.
    pub fn check(&self) -> Result<(), DiscretiseError> {
        let bad = |field, value, requirement| {
            Err(DiscretiseError::InvalidParam {
                field,
                value,
                requirement,
            })
        };
        if self.components == 0 {
            return bad("components", 0.0, "must be >= 1");
        }
        if self.restarts == 0 {
            return bad("restarts", 0.0, "must be >= 1");
        }
        if !(self.reg_covariance > 0.0 && self.reg_covariance.is_finite()) {
            return bad(
                "reg_covariance",
                self.reg_covariance,
                "must be finite and > 0 (rad^2)",
            );
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "must be >= 1");
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad("tolerance", self.tolerance, "must be finite and > 0");
        }
        if self.subsample == 0 {
            return bad("subsample", 0.0, "must be >= 1 (1 = use every sample)");
        }
        if !(self.reward_sharpness >= 0.0 && self.reward_sharpness.is_finite()) {
            return bad(
                "reward_sharpness",
                self.reward_sharpness,
                "must be finite and >= 0",
            );
        }
        match self.goal {
            GoalChoice::Last => {}
            GoalChoice::State(n) if n >= self.components => {
                return bad(
                    "goal",
                    n as f64,
                    "must be a state below the number of components",
                );
            }
            GoalChoice::State(_) => {}
            GoalChoice::Joints(q) => {
                if let Some(v) = q.iter().find(|v| !v.is_finite()) {
                    return bad("goal", *v, "joint positions must be finite (rad)");
                }
                // The samples' bound: beyond it every component's log-density is -inf and the
                // goal would silently become state 0.
                if let Some(v) = q.iter().find(|v| v.abs() > MAX_ABS_JOINT_RAD) {
                    return bad("goal", *v, "joint positions must be within +-100 rad");
                }
            }
        }
        Ok(())
    }
}

/// Which matrix failed to factorise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatrixName {
    /// The covariance of one component.
    Covariance { component: usize },
    /// S_a + S_b in the overlap of components `a` and `b`.
    OverlapSum { a: usize, b: usize },
}

impl std::fmt::Display for MatrixName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MatrixName::Covariance { component } => {
                write!(f, "covariance of component {component}")
            }
            MatrixName::OverlapSum { a, b } => {
                write!(f, "S_{a} + S_{b} (overlap of components {a} and {b})")
            }
        }
    }
}

/// Why [`discretise`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiscretiseError {
    /// A parameter is out of range.
    #[error("invalid parameter `{field}` = {value}: {requirement}")]
    InvalidParam {
        field: &'static str,
        value: f64,
        requirement: &'static str,
    },
    /// There is nothing to fit.
    #[error("no joint samples: there are no episodes or every episode is empty")]
    NoSamples,
    /// A joint position is NaN or infinite.
    #[error("episode {episode_id}, sample {sample_index}: joint {joint} is {value}, not finite")]
    NonFiniteSample {
        episode_id: u32,
        sample_index: usize,
        joint: usize,
        value: f64,
    },
    /// A joint position is too large to be a joint angle.
    #[error(
        "episode {episode_id}, sample {sample_index}: joint {joint} is {value:?} rad, beyond \
         +-{limit} rad: not a joint angle"
    )]
    SampleOutOfRange {
        episode_id: u32,
        sample_index: usize,
        joint: usize,
        value: f64,
        limit: f64,
    },
    /// EM cannot place K components on fewer than K distinct points.
    #[error(
        "only {distinct} distinct joint states among the {fit_samples} samples used for fitting, \
         fewer than the {components} components; record more varied states, use fewer \
         components or a smaller `subsample` stride"
    )]
    TooFewDistinctStates {
        distinct: usize,
        fit_samples: usize,
        components: usize,
    },
    /// Every restart at every regularisation level failed.
    #[error(
        "all {attempts} GMM fits failed (regularisation raised up to {max_reg_covariance:e} rad^2); \
         last linfa error: {last_error}. Try a larger `max_iterations` or `tolerance`, a larger \
         `reg_covariance`, or fewer components"
    )]
    AllFitsFailed {
        attempts: usize,
        max_reg_covariance: f64,
        last_error: String,
    },
    /// A covariance or a sum of two covariances could not be Cholesky-factorised.
    #[error("{matrix} is not positive definite (Cholesky pivot {pivot} = {value})")]
    NotPositiveDefinite {
        matrix: MatrixName,
        pivot: usize,
        value: f64,
    },
    /// No non-empty episode has `demonstration && reached_goal`.
    #[error(
        "no non-empty demonstration reached the goal, so the goal state is undefined; record at \
         least one successful demonstration (demonstration = true, reached_goal = true)"
    )]
    NoSuccessfulDemonstration,
    /// No episode has two samples, so no transition was ever recorded.
    #[error(
        "no episode has two consecutive samples, so the adjacency threshold (lowest overlap \
         between the states of consecutive samples) is undefined"
    )]
    NoTransitions,
}

/// Outcome of one GMM restart.
#[derive(Debug, Clone, PartialEq)]
pub enum RestartOutcome {
    /// Mean log-likelihood per fitted sample (nats).
    Fitted { log_likelihood: f64 },
    /// linfa's error text (or ours, for a non-finite or non-positive-definite result).
    Failed { error: String },
}

/// Record of one GMM restart, also passed to the [`discretise_observed`] callback.
#[derive(Debug, Clone, PartialEq)]
pub struct RestartReport {
    /// Index over all restarts of this call, including earlier regularisation levels; the
    /// restart's seed stream is `seed::stream(seed, "gmm", attempt)`.
    pub attempt: usize,
    /// Index within its regularisation level (0..restarts).
    pub restart: usize,
    /// Regularisation used, rad^2.
    pub reg_covariance: f64,
    /// Log-likelihood or error text.
    pub outcome: RestartOutcome,
}

/// The discretised joint space: the mixture, the state graph and the reward.
#[derive(Debug, Clone, PartialEq)]
pub struct Discretisation {
    /// Component means, rad.
    pub means: Vec<[f64; DIM]>,
    /// Component covariances (regularisation included), rad^2.
    pub covariances: Vec<Mat7>,
    /// Mixing weights (sum 1).
    pub weights: Vec<f64>,
    /// Mean log-likelihood per fitted sample of the kept fit (nats; joint angles in rad).
    pub log_likelihood: f64,
    /// Regularisation of the kept fit (rad^2): `params.reg_covariance`, or larger if every
    /// restart at the lower levels failed.
    pub reg_covariance: f64,
    /// Number of samples the mixture was fitted to (after `subsample`).
    pub fit_samples: usize,
    /// Restarts run, over all regularisation levels.
    pub restarts_tried: usize,
    /// Restarts that failed.
    pub restarts_failed: usize,
    /// Every restart, in order.
    pub restarts: Vec<RestartReport>,
    /// ln ∫ N_i N_j dx for every pair of components (symmetric, K x K).
    pub log_overlap: Vec<Vec<f64>>,
    /// Lowest `log_overlap[c(x_t)][c(x_{t+1})]` over consecutive recorded samples.
    pub threshold: f64,
    /// `log_overlap >= threshold`; symmetric, true on the diagonal.
    pub adjacent: Vec<Vec<bool>>,
    /// The state where the ball is tipped into the cup: the most common state of the last
    /// sample of the successful demonstrations (ties: lowest index).
    pub goal: usize,
    /// The true reward weights w* (one-hot features, so per-state rewards); see
    /// [`reward_weights`]. All positive, sum 1, maximal at `goal`.
    pub reward: Vec<f64>,
    /// Per input episode (same order): the most likely state of each sample with consecutive
    /// repeats collapsed. Consecutive entries are always adjacent.
    pub sequences: Vec<Vec<usize>>,
}

impl Discretisation {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.means.len()
    }

    /// The most likely component of joint configuration `q` (rad): largest posterior
    /// responsibility, ties to the lowest index. For a non-finite `q` the result is 0.
    pub fn assign(&self, q: &[f64; DIM]) -> usize {
        let mix = gmm::Mixture::lenient(&self.means, &self.covariances, &self.weights);
        mix.assign_with(q, &mut Vec::with_capacity(self.n_states()))
    }

    /// [`Discretisation::assign`] for many configurations (factorises the covariances once).
    pub fn assign_all(&self, qs: &[[f64; DIM]]) -> Vec<usize> {
        let mix = gmm::Mixture::lenient(&self.means, &self.covariances, &self.weights);
        let mut scratch = Vec::with_capacity(self.n_states());
        qs.iter()
            .map(|q| mix.assign_with(q, &mut scratch))
            .collect()
    }

    /// ln p(q) of the mixture (q in rad), computed in log space.
    pub fn log_density(&self, q: &[f64; DIM]) -> f64 {
        let mix = gmm::Mixture::lenient(&self.means, &self.covariances, &self.weights);
        mix.log_density_with(q, &mut Vec::with_capacity(self.n_states()))
    }
}

/// [`discretise_observed`] without a callback.
pub fn discretise(
    episodes: &[Episode],
    params: &DiscretiseParams,
    seed: u64,
) -> Result<Discretisation, DiscretiseError> {
    discretise_observed(episodes, params, seed, &mut |_| {})
}

/// Fits the mixture to all samples of `episodes` and derives the state graph and reward.
/// `on_restart` is called after each GMM restart (for progress and timing). Deterministic: the
/// same inputs and `seed` give bit-identical output.
pub fn discretise_observed(
    episodes: &[Episode],
    params: &DiscretiseParams,
    seed: u64,
    on_restart: &mut dyn FnMut(&RestartReport),
) -> Result<Discretisation, DiscretiseError> {
    params.check()?;

    // Validate all input before the expensive fit, so a bad recording fails in milliseconds,
    // and before linfa sees it: finite and within +-MAX_ABS_JOINT_RAD.
    for ep in episodes {
        for (i, q) in ep.states.iter().enumerate() {
            if let Some((j, &v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(DiscretiseError::NonFiniteSample {
                    episode_id: ep.id,
                    sample_index: i,
                    joint: j,
                    value: v,
                });
            }
            if let Some((j, &v)) = q
                .iter()
                .enumerate()
                .find(|(_, v)| v.abs() > MAX_ABS_JOINT_RAD)
            {
                return Err(DiscretiseError::SampleOutOfRange {
                    episode_id: ep.id,
                    sample_index: i,
                    joint: j,
                    value: v,
                    limit: MAX_ABS_JOINT_RAD,
                });
            }
        }
    }
    let all: Vec<[f64; DIM]> = episodes
        .iter()
        .flat_map(|e| e.states.iter().copied())
        .collect();
    if all.is_empty() {
        return Err(DiscretiseError::NoSamples);
    }
    if !episodes
        .iter()
        .any(|e| e.demonstration && e.reached_goal && !e.states.is_empty())
    {
        return Err(DiscretiseError::NoSuccessfulDemonstration);
    }
    if !episodes.iter().any(|e| e.states.len() >= 2) {
        return Err(DiscretiseError::NoTransitions);
    }
    let fit_data: Vec<[f64; DIM]> = all.iter().step_by(params.subsample).copied().collect();
    // EM cannot place K components on fewer than K distinct points (linfa then fails with an
    // empty cluster or a singular covariance on every restart); say so directly. `+ 0.0` maps
    // -0.0 to 0.0 so the two count as one point.
    let distinct: BTreeSet<[u64; DIM]> = fit_data
        .iter()
        .map(|q| q.map(|v| (v + 0.0).to_bits()))
        .collect();
    if distinct.len() < params.components {
        return Err(DiscretiseError::TooFewDistinctStates {
            distinct: distinct.len(),
            fit_samples: fit_data.len(),
            components: params.components,
        });
    }

    let (fitted, restarts) = gmm::fit(&fit_data, params, seed, on_restart)?;
    let k = params.components;
    let mut scratch = Vec::with_capacity(k);
    let labels: Vec<Vec<usize>> = episodes
        .iter()
        .map(|e| {
            e.states
                .iter()
                .map(|q| fitted.mixture.assign_with(q, &mut scratch))
                .collect()
        })
        .collect();

    let log_overlap = graph::log_overlap_matrix(&fitted.means, &fitted.covariances)?;
    let threshold =
        graph::transition_threshold(&labels, &log_overlap).ok_or(DiscretiseError::NoTransitions)?;
    let adjacent = graph::adjacency(&log_overlap, threshold);

    let last_labels: Vec<usize> = episodes
        .iter()
        .zip(&labels)
        .filter(|(e, _)| e.demonstration && e.reached_goal)
        .filter_map(|(_, l)| l.last().copied())
        .collect();
    let goal = match params.goal {
        GoalChoice::Last => {
            graph::most_common(&last_labels, k).ok_or(DiscretiseError::NoSuccessfulDemonstration)?
        }
        GoalChoice::State(n) => n,
        GoalChoice::Joints(q) => fitted.mixture.assign_with(&q, &mut scratch),
    };
    let reward = graph::reward_weights(&log_overlap, goal, params.reward_sharpness)?;

    let sequences: Vec<Vec<usize>> = labels.iter().map(|l| graph::collapse(l)).collect();
    // By construction of the threshold every recorded transition is adjacent.
    debug_assert!(
        sequences
            .iter()
            .all(|s| s.windows(2).all(|w| adjacent[w[0]][w[1]]))
    );

    let restarts_failed = restarts
        .iter()
        .filter(|r| matches!(r.outcome, RestartOutcome::Failed { .. }))
        .count();
    Ok(Discretisation {
        means: fitted.means,
        covariances: fitted.covariances,
        weights: fitted.weights,
        log_likelihood: fitted.log_likelihood,
        reg_covariance: fitted.reg_covariance,
        fit_samples: fit_data.len(),
        restarts_tried: restarts.len(),
        restarts_failed,
        restarts,
        log_overlap,
        threshold,
        adjacent,
        goal,
        reward,
        sequences,
    })
}
