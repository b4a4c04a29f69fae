//! The training loop: a strategy chooses minibatches, the online MaxEnt learner steps on them,
//! and both error metrics are measured after every step. Returns the whole history.

use rand::Rng;

use super::{Strategy, Task, grow_lambda, self_paced_loss};
use crate::irl::metrics::{feature_error, reward_error};
use crate::irl::occupancy::{
    Horizon, feature_expectation_mc, features_from_each_start, features_from_visitation,
    visitation_finite,
};
use crate::irl::{IrlError, LearningRate, MaxEntLearner, SoftVi};

/// How the learner computes its own feature expectation mu_pi_wt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeatureEstimate {
    /// Exact, by occupancy propagation.
    #[default]
    Exact,
    /// Mean of `rollouts` sampled trajectories from the minibatch's starts.
    MonteCarlo { rollouts: usize },
}

/// Which start distribution the learner's own mu_pi_wt is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LearnerStart {
    /// The minibatch's own start states: the step is the minibatch log-likelihood's gradient.
    #[default]
    Minibatch,
    /// The MDP's start distribution P0 (all demonstrations' starts), as in a literal reading
    /// of Algorithm 1 and the derivation of the teacher's objective in Section 4.
    Global,
}

/// Everything that happened in one training run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// ||mu_pi_w - mu_pi*||_2 at w_0, w_1, ..., w_T.
    pub feature_error: Vec<f64>,
    /// <w*, mu_pi* - mu_pi_w> at w_0, ..., w_T.
    pub reward_error: Vec<f64>,
    /// Demonstrations stepped on at each step (the batch learner's are all of them, not listed).
    pub taken: Vec<Vec<usize>>,
    /// SPIRL's lambda at each step (empty for other strategies).
    pub lambda: Vec<f64>,
    /// w_0, w_1, ..., w_T, when asked for (`keep_weights`).
    pub weights: Vec<Vec<f64>>,
    /// w_T.
    pub final_weights: Vec<f64>,
    /// Soft value iteration work of the whole run.
    pub solver_work: crate::irl::soft_vi::SolveStats,
}

/// Learner and measurement settings of a training run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainConfig {
    pub soft_vi: SoftVi,
    pub estimate: FeatureEstimate,
    pub rate: LearningRate,
    pub learner_start: LearnerStart,
    /// Keep w_t of every step in the history.
    pub keep_weights: bool,
}

/// Train from `w0` with `strategy`. `order_rng` shuffles the random teacher's order,
/// `rollout_rng` drives Monte-Carlo feature expectations.
pub fn train(
    task: &Task,
    strategy: Strategy,
    w0: Vec<f64>,
    config: &TrainConfig,
    order_rng: &mut impl Rng,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    let mdp = &task.mdp;
    let n = task.n_demos();
    let h = task.horizon;
    let mut history = History::default();
    if config.keep_weights {
        history.weights.push(w0.clone());
    }
    let mut learner = MaxEntLearner::new(mdp, w0, config.soft_vi, config.rate)?;
    let mut p_values = vec![0.0; mdp.policy_pattern().1.len()];
    let order = match strategy {
        Strategy::Teacher(t) => t.order(task, order_rng),
        _ => Vec::new(),
    };
    let mut remaining: Vec<usize> = (0..n).collect();
    let mut lambda = 0.0;
    let all: Vec<usize> = (0..n).collect();
    let n_a = mdp.n_actions();
    let gamma = mdp.gamma();
    loop {
        let step = learner.steps();
        let done = match strategy {
            Strategy::Teacher(_) | Strategy::Omniscient | Strategy::Batch => step == n,
            Strategy::SelfPaced { .. } => remaining.is_empty(),
        };
        let solver = learner.solve()?;
        let policy = solver.policy().to_vec();
        solver.policy_matrix(&mut p_values);
        if done {
            let visits = visitation_finite(mdp, &p_values, &[mdp.start()], h);
            let mu = features_from_visitation(mdp, &policy, &visits[0]);
            record_errors(&mut history, task, &mu);
            break;
        }
        let batch: Vec<usize> = match strategy {
            Strategy::Teacher(_) => vec![order[step]],
            Strategy::Batch => all.clone(),
            Strategy::Omniscient => {
                let each = features_from_each_start(mdp, &policy, &p_values, h);
                let d = mdp.n_features();
                let global = (config.learner_start == LearnerStart::Global).then(|| {
                    let visits = visitation_finite(mdp, &p_values, &[mdp.start()], h);
                    features_from_visitation(mdp, &policy, &visits[0])
                });
                let eta = config.rate.eta(step + 1);
                let w = learner.weights();
                let score = |i: usize| -> f64 {
                    let s0 = task.demos[i]
                        .start_state()
                        .expect("demonstrations are not empty");
                    let m = global.as_deref().unwrap_or(&each[s0 * d..(s0 + 1) * d]);
                    (0..d)
                        .map(|k| {
                            let x = w[k] + eta * (task.demo_features[i][k] - m[k])
                                - task.true_weights[k];
                            x * x
                        })
                        .sum()
                };
                let (pos, _) = remaining.iter().map(|&i| score(i)).enumerate().fold(
                    (0, f64::INFINITY),
                    |best, (p, v)| if v < best.1 { (p, v) } else { best },
                );
                vec![remaining.remove(pos)]
            }
            Strategy::SelfPaced { lambda_step } => {
                let log_pi = solver.log_policy();
                let losses: Vec<f64> = remaining
                    .iter()
                    .map(|&i| self_paced_loss(&task.demos[i], &log_pi, n_a, gamma))
                    .collect();
                let min = losses.iter().copied().fold(f64::INFINITY, f64::min);
                lambda = grow_lambda(lambda, lambda_step, min);
                let mut taken = Vec::new();
                let mut kept = Vec::new();
                for (&i, &l) in remaining.iter().zip(&losses) {
                    if l <= lambda {
                        taken.push(i)
                    } else {
                        kept.push(i)
                    }
                }
                remaining = kept;
                history.lambda.push(lambda);
                taken
            }
        };
        // The minibatch's start distribution, for the learner's own mu_pi_wt.
        let mut batch_start = vec![0.0; mdp.n_states()];
        for &i in &batch {
            let s0 = task.demos[i]
                .start_state()
                .expect("demonstrations are not empty");
            batch_start[s0] += 1.0 / batch.len() as f64;
        }
        if config.learner_start == LearnerStart::Global {
            batch_start.copy_from_slice(mdp.start());
        }
        let same_start = batch_start.as_slice() == mdp.start();
        let exact = config.estimate == FeatureEstimate::Exact;
        let starts: Vec<&[f64]> = if exact && !same_start {
            vec![mdp.start(), &batch_start]
        } else {
            vec![mdp.start()]
        };
        let visits = visitation_finite(mdp, &p_values, &starts, h);
        let mu_all = features_from_visitation(mdp, &policy, &visits[0]);
        record_errors(&mut history, task, &mu_all);
        let mu_learner = match config.estimate {
            FeatureEstimate::Exact if same_start => mu_all,
            FeatureEstimate::Exact => features_from_visitation(mdp, &policy, &visits[1]),
            FeatureEstimate::MonteCarlo { rollouts } => feature_expectation_mc(
                mdp,
                &policy,
                &batch_start,
                Horizon::Finite(h),
                rollouts,
                rollout_rng,
            ),
        };
        let d = mdp.n_features();
        let mut mu_demos = vec![0.0; d];
        for &i in &batch {
            for (m, x) in mu_demos.iter_mut().zip(&task.demo_features[i]) {
                *m += x / batch.len() as f64;
            }
        }
        learner.step(&mu_demos, &mu_learner)?;
        if config.keep_weights {
            history.weights.push(learner.weights().to_vec());
        }
        history.taken.push(if strategy == Strategy::Batch {
            Vec::new()
        } else {
            batch
        });
    }
    history.final_weights = learner.weights().to_vec();
    history.solver_work = learner.solver().totals();
    Ok(history)
}

fn record_errors(history: &mut History, task: &Task, mu: &[f64]) {
    history
        .feature_error
        .push(feature_error(mu, &task.expert_features));
    history
        .reward_error
        .push(reward_error(&task.true_weights, &task.expert_features, mu));
}
