//! The training loop: a strategy chooses minibatches, the online MaxEnt learner steps on them,
//! and both error metrics are measured after every step. Returns the whole history.
//!
//! [`train`] dispatches to one function per strategy, each a loop of Algorithm 1 (solve for
//! pi_wt, choose Xi_t, step): a teacher's fixed order (`train_in_order`), the omniscient
//! teacher (`train_omniscient`), SPIRL's Algorithm 3 (`train_self_paced`) and the batch
//! baseline (`train_batch`). What they share, the learner's solve, its step and the
//! measurements, is `OnlineRun`.
//!
//! Two choices scale what the learner sees and what is reported ([`TrainConfig`]):
//! [`Normalise`] (default none) multiplies every feature expectation by (1 - gamma), in the
//! gradient and in both error metrics, and `error_scale` (default 1) multiplies the reported
//! errors only. The optimizer is [`TrainConfig::rate`] (default the paper's eta_t = 1/t).

use rand::Rng;

use super::{Strategy, Task, Teacher, grow_lambda, self_paced_loss};
use crate::irl::metrics::{feature_error, reward_error};
use crate::irl::occupancy::{
    Horizon, feature_expectation_mc, features_from_each_start, features_from_visitation,
    visitation_finite,
};
use crate::irl::{IrlError, MaxEntLearner, Optimizer, SoftVi};

/// How the learner computes its own feature expectation mu_pi_wt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FeatureEstimate {
    /// Exact, by occupancy propagation.
    #[default]
    Exact,
    /// Mean of `rollouts` sampled trajectories from the minibatch's starts, 1 to
    /// [`MAX_MC_ROLLOUTS`].
    MonteCarlo { rollouts: usize },
}

/// Most Monte-Carlo rollouts per feature expectation (10^6). Every learner step samples that
/// many trajectories of H steps, so the cap bounds a step at ~10^6 H samples (seconds); at
/// 10^6 the estimate's standard error is already ~0.1% of mu's scale, and past that the exact
/// estimate ([`FeatureEstimate::Exact`], H passes over the transitions) is both cheaper and
/// exact.
pub const MAX_MC_ROLLOUTS: usize = 1_000_000;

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

impl LearnerStart {
    pub const ALL: [LearnerStart; 2] = [LearnerStart::Minibatch, LearnerStart::Global];

    /// `minibatch` or `global`.
    pub fn name(self) -> &'static str {
        match self {
            LearnerStart::Minibatch => "minibatch",
            LearnerStart::Global => "global",
        }
    }

    /// The reading named `name` ([`LearnerStart::name`]).
    pub fn parse(name: &str) -> Option<LearnerStart> {
        LearnerStart::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// How feature expectations are normalised, in the learner's gradient and in the reported
/// errors alike. The default is [`Normalise::None`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, PartialOrd, Ord, Hash)]
pub enum Normalise {
    /// mu = E[sum_t gamma^t phi(s_t, a_t)] as it is.
    #[default]
    None,
    /// mu times (1 - gamma), a weighted average of phi (sum_t (1 - gamma) gamma^t = 1 for
    /// H = infinity): the gradient g_t = (1 - gamma) (mu_Xi_t - mu_pi_wt) and both errors are
    /// (1 - gamma) times their unnormalised values.
    Discount,
}

impl Normalise {
    pub const ALL: [Normalise; 2] = [Normalise::None, Normalise::Discount];

    pub fn name(self) -> &'static str {
        match self {
            Normalise::None => "none",
            Normalise::Discount => "discount",
        }
    }

    /// Parse `none` or `discount` (the inverse of [`Normalise::name`]).
    pub fn parse(name: &str) -> Option<Normalise> {
        Normalise::ALL.into_iter().find(|n| n.name() == name)
    }

    /// The factor on feature expectations at discount `gamma`: 1 or 1 - gamma.
    pub fn factor(self, gamma: f64) -> f64 {
        match self {
            Normalise::None => 1.0,
            Normalise::Discount => 1.0 - gamma,
        }
    }
}

/// Everything that happened in one training run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct History {
    /// ||mu_pi_w - mu_pi*||_2 at w_0, w_1, ..., w_T (times the normalisation's factor and
    /// `error_scale`).
    pub feature_error: Vec<f64>,
    /// <w*, mu_pi* - mu_pi_w> at w_0, ..., w_T (times the normalisation's factor and
    /// `error_scale`).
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

/// Learner and measurement settings of a training run. [`TrainConfig::default`] is the
/// paper's setting with [`SoftVi::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainConfig {
    pub soft_vi: SoftVi,
    /// How mu_pi_wt is computed, default exact.
    pub estimate: FeatureEstimate,
    /// The optimizer ([`Optimizer`]), default the paper's eta_t = 1/t.
    pub rate: Optimizer,
    /// Where mu_pi_wt starts, default the minibatch's starts.
    pub learner_start: LearnerStart,
    /// Keep w_t of every step in the history, default false.
    pub keep_weights: bool,
    /// The feature expectations' normalisation, in the gradient and the errors, default none.
    pub normalise: Normalise,
    /// A factor on the reported errors only (not the gradient), finite and > 0, default 1.
    pub error_scale: f64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            soft_vi: SoftVi::default(),
            estimate: FeatureEstimate::default(),
            rate: Optimizer::default(),
            learner_start: LearnerStart::default(),
            keep_weights: false,
            normalise: Normalise::default(),
            error_scale: 1.0,
        }
    }
}

/// Train from `w0` with `strategy`. `order_rng` shuffles the random teacher's order,
/// `rollout_rng` drives Monte-Carlo feature expectations. A Monte-Carlo estimate needs 1 to
/// [`MAX_MC_ROLLOUTS`] rollouts, SPIRL a finite lambda step > 0, the optimizer valid values
/// ([`Optimizer::check`]) and `error_scale` a finite number > 0.
pub fn train(
    task: &Task,
    strategy: Strategy,
    w0: Vec<f64>,
    config: &TrainConfig,
    order_rng: &mut impl Rng,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    if let FeatureEstimate::MonteCarlo { rollouts } = config.estimate
        && !(1..=MAX_MC_ROLLOUTS).contains(&rollouts)
    {
        return Err(IrlError::Parameter {
            name: "Monte-Carlo rollouts",
            value: rollouts as f64,
            expected: "between 1 and 10^6 (MAX_MC_ROLLOUTS); use the exact estimate beyond",
        });
    }
    if !(config.error_scale.is_finite() && config.error_scale > 0.0) {
        return Err(IrlError::Parameter {
            name: "error_scale",
            value: config.error_scale,
            expected: "a finite number > 0",
        });
    }
    // (The optimizer is checked by `MaxEntLearner::new`, each strategy's first work.)
    if let Strategy::SelfPaced { lambda_step } = strategy
        && !(lambda_step.is_finite() && lambda_step > 0.0)
    {
        return Err(IrlError::Parameter {
            name: "SPIRL lambda step",
            value: lambda_step,
            expected: "a finite number > 0",
        });
    }
    match strategy {
        Strategy::Teacher(teacher) => {
            train_in_order(task, teacher, w0, config, order_rng, rollout_rng)
        }
        Strategy::Omniscient => train_omniscient(task, w0, config, rollout_rng),
        Strategy::SelfPaced { lambda_step } => {
            train_self_paced(task, lambda_step, w0, config, rollout_rng)
        }
        Strategy::Batch => train_batch(task, w0, config, rollout_rng),
    }
}

/// Algorithm 1 (Online MaxEnt IRL) with a teacher's curriculum: the teacher orders the pool
/// once (random, R-CIRL, P-CIRL of Section 4.1, or their reversals), then gives one
/// demonstration per step, each once.
fn train_in_order(
    task: &Task,
    teacher: Teacher,
    w0: Vec<f64>,
    config: &TrainConfig,
    order_rng: &mut impl Rng,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    let mut run = OnlineRun::start(task, w0, config)?;
    let order = teacher.order(task, order_rng);
    for i in order {
        run.solve()?;
        run.step(&[i], rollout_rng)?;
        run.history.taken.push(vec![i]);
    }
    run.finish()
}

/// Algorithm 1 with the omniscient teacher of Section 4 ("Theoretical Insights"): at each
/// step the greedy teacher, who sees w_t, gives the remaining demonstration that minimises
/// ||w_{t+1} - w*||^2 (see [`OnlineRun::omniscient_choice`]). A reference upper bound.
fn train_omniscient(
    task: &Task,
    w0: Vec<f64>,
    config: &TrainConfig,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    let mut run = OnlineRun::start(task, w0, config)?;
    let mut remaining: Vec<usize> = (0..task.n_demos()).collect();
    for _ in 0..task.n_demos() {
        run.solve()?;
        let i = remaining.remove(run.omniscient_choice(&remaining));
        run.step(&[i], rollout_rng)?;
        run.history.taken.push(vec![i]);
    }
    run.finish()
}

/// Algorithm 3 (SPIRL): at step t, with pi_wt from soft value iteration, take every remaining
/// demonstration whose loss -sum_t gamma^t log pi_wt(a_t|s_t) is at most lambda, step on their
/// mean and remove them. lambda starts at 0 and, when no demonstration qualifies ("lambda is
/// too small"), grows by whole multiples of `lambda_step` until one does ([`grow_lambda`]).
/// Every step takes at least one demonstration, so the loop ends after at most the pool's
/// size of steps; a loss that is NaN is an error.
fn train_self_paced(
    task: &Task,
    lambda_step: f64,
    w0: Vec<f64>,
    config: &TrainConfig,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    let mdp = &task.mdp;
    let (n_a, gamma) = (mdp.n_actions(), mdp.gamma());
    let mut run = OnlineRun::start(task, w0, config)?;
    let mut remaining: Vec<usize> = (0..task.n_demos()).collect();
    let mut lambda = 0.0;
    while !remaining.is_empty() {
        run.solve()?;
        let log_pi = run.learner.solver().log_policy();
        let losses: Vec<f64> = remaining
            .iter()
            .map(|&i| self_paced_loss(&task.demos[i], &log_pi, n_a, gamma))
            .collect();
        if let Some(at) = losses.iter().position(|l| l.is_nan()) {
            return Err(IrlError::NonFiniteResult {
                quantity: "SPIRL loss of demonstration, index in the pool",
                index: remaining.get(at).copied().unwrap_or(0),
                value: f64::NAN,
            });
        }
        let min = losses.iter().copied().fold(f64::INFINITY, f64::min);
        // (grow_lambda returns lambda >= the smallest loss, so the step takes at least one
        // demonstration.)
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
        run.history.lambda.push(lambda);
        run.step(&taken, rollout_rng)?;
        run.history.taken.push(taken);
    }
    run.finish()
}

/// The batch baseline: Algorithm 1 with Xi_t = the whole pool at every step, for as many steps
/// as the pool has demonstrations (the history lists no minibatches).
fn train_batch(
    task: &Task,
    w0: Vec<f64>,
    config: &TrainConfig,
    rollout_rng: &mut impl Rng,
) -> Result<History, IrlError> {
    let mut run = OnlineRun::start(task, w0, config)?;
    let all: Vec<usize> = (0..task.n_demos()).collect();
    for _ in 0..task.n_demos() {
        run.solve()?;
        run.step(&all, rollout_rng)?;
        run.history.taken.push(Vec::new());
    }
    run.finish()
}

/// The online MaxEnt learner of Algorithm 1 in a training run, with what every strategy
/// shares: pi_wt and P_pi_wt of the last solve, and the history measured so far.
struct OnlineRun<'t> {
    task: &'t Task,
    config: &'t TrainConfig,
    learner: MaxEntLearner<'t>,
    /// pi_wt, `[S * A]`, of the last [`OnlineRun::solve`].
    policy: Vec<f64>,
    /// P_pi_wt on the MDP's policy pattern, of the last [`OnlineRun::solve`].
    p_values: Vec<f64>,
    /// mu_pi_wt from P0 at the last solve, when the omniscient teacher already computed it
    /// for the step to take ([`global_features`]).
    mu_global: Option<Vec<f64>>,
    history: History,
}

impl<'t> OnlineRun<'t> {
    /// Initialise w_0.
    fn start(task: &'t Task, w0: Vec<f64>, config: &'t TrainConfig) -> Result<Self, IrlError> {
        let mdp = &task.mdp;
        let mut history = History::default();
        if config.keep_weights {
            history.weights.push(w0.clone());
        }
        let learner = MaxEntLearner::new(mdp, w0, config.soft_vi, config.rate)?;
        Ok(OnlineRun {
            task,
            config,
            learner,
            policy: Vec::new(),
            p_values: vec![0.0; mdp.policy_pattern().1.len()],
            mu_global: None,
            history,
        })
    }

    /// Compute pi_wt via soft value iteration (warm-started), and P_pi_wt.
    fn solve(&mut self) -> Result<(), IrlError> {
        let solver = self.learner.solve()?;
        self.policy = solver.policy().to_vec();
        solver.policy_matrix(&mut self.p_values);
        self.mu_global = None;
        Ok(())
    }

    /// Measure both errors at w_t, then take the optimizer's step on
    /// g_t = c (mu_Xi_t - mu_pi_wt) (c the normalisation's factor; for SGD
    /// w_{t+1} = w_t + eta_t g_t) on the minibatch `batch` (indices into the pool), with
    /// mu_pi_wt from the minibatch's starts or from P0 (`TrainConfig::learner_start`), exact
    /// or by Monte-Carlo. Needs a [`OnlineRun::solve`] at w_t first.
    fn step(&mut self, batch: &[usize], rollout_rng: &mut impl Rng) -> Result<(), IrlError> {
        let (task, config) = (self.task, self.config);
        let mdp = &task.mdp;
        let batch_start = learner_start_distribution(task, batch, config.learner_start);
        let same_start = batch_start.as_slice() == mdp.start();
        let exact = config.estimate == FeatureEstimate::Exact;
        // mu_pi_wt from P0 (the errors' mu), and from the minibatch's starts when the exact
        // estimate needs both (one propagation for the two).
        let (mu_all, mu_batch) = if exact && !same_start {
            let starts = [mdp.start(), batch_start.as_slice()];
            let visits = visitation_finite(mdp, &self.p_values, &starts, task.horizon);
            let mu_all = features_from_visitation(mdp, &self.policy, &visits[0]);
            let mu_batch = features_from_visitation(mdp, &self.policy, &visits[1]);
            (mu_all, Some(mu_batch))
        } else {
            let mu_all = self
                .mu_global
                .take()
                .unwrap_or_else(|| global_features(task, &self.policy, &self.p_values));
            (mu_all, None)
        };
        record_errors(&mut self.history, task, config, &mu_all);
        let mu_learner = match config.estimate {
            FeatureEstimate::Exact => mu_batch.unwrap_or(mu_all),
            FeatureEstimate::MonteCarlo { rollouts } => feature_expectation_mc(
                mdp,
                &self.policy,
                &batch_start,
                Horizon::Finite(task.horizon),
                rollouts,
                rollout_rng,
            ),
        };
        let mu_demos = minibatch_features(task, batch);
        let grad = gradient(task, config, &mu_demos, &mu_learner);
        self.learner.step_gradient(&grad)?;
        if config.keep_weights {
            self.history.weights.push(self.learner.weights().to_vec());
        }
        Ok(())
    }

    /// The omniscient teacher's choice at w_t: the position in `remaining` of the
    /// demonstration xi minimising ||w_{t+1}(xi) - w*||^2, w_{t+1}(xi) the learner's
    /// [`MaxEntLearner::preview`] of its step on xi (w_t + eta_t (mu_xi - mu_pi_wt) for SGD),
    /// with mu_pi_wt from xi's own start (or from P0 under [`LearnerStart::Global`]); the
    /// first of equals. Needs a [`OnlineRun::solve`] at w_t first; under
    /// [`LearnerStart::Global`] it keeps P0's mu_pi_wt for the [`OnlineRun::step`] that follows.
    fn omniscient_choice(&mut self, remaining: &[usize]) -> usize {
        let (task, config) = (self.task, self.config);
        let mdp = &task.mdp;
        let d = mdp.n_features();
        // Under P0 every candidate's mu_pi_wt is the one the step then takes (kept for it);
        // otherwise each candidate's comes from its own start.
        let global = config.learner_start == LearnerStart::Global;
        if global && self.mu_global.is_none() {
            self.mu_global = Some(global_features(task, &self.policy, &self.p_values));
        }
        let each = if global {
            Vec::new()
        } else {
            features_from_each_start(mdp, &self.policy, &self.p_values, task.horizon)
        };
        let learner_mu = |i: usize| -> &[f64] {
            match self.mu_global.as_deref() {
                Some(mu) if global => mu,
                _ => {
                    let s0 = task.demos[i]
                        .start_state()
                        .expect("demonstrations are not empty");
                    &each[s0 * d..(s0 + 1) * d]
                }
            }
        };
        let score = |i: usize| -> f64 {
            let m = learner_mu(i);
            let next = self
                .learner
                .preview(&gradient(task, config, &task.demo_features[i], m));
            (0..d)
                .map(|k| {
                    let x = next[k] - task.true_weights[k];
                    x * x
                })
                .sum()
        };
        let (pos, _) = remaining.iter().map(|&i| score(i)).enumerate().fold(
            (0, f64::INFINITY),
            |best, (p, v)| if v < best.1 { (p, v) } else { best },
        );
        pos
    }

    /// Solve at w_T, measure both errors there, and close the history.
    fn finish(mut self) -> Result<History, IrlError> {
        self.solve()?;
        let mu = global_features(self.task, &self.policy, &self.p_values);
        record_errors(&mut self.history, self.task, self.config, &mu);
        self.history.final_weights = self.learner.weights().to_vec();
        self.history.solver_work = self.learner.solver().totals();
        Ok(self.history)
    }
}

/// mu_pi_wt from the MDP's start distribution P0 over the task's horizon, of the policy
/// `policy` and its `p_values` (the errors' mu, and the learner's under
/// [`LearnerStart::Global`]).
fn global_features(task: &Task, policy: &[f64], p_values: &[f64]) -> Vec<f64> {
    let mdp = &task.mdp;
    let visits = visitation_finite(mdp, p_values, &[mdp.start()], task.horizon);
    features_from_visitation(mdp, policy, &visits[0])
}

/// The start distribution of the learner's own mu_pi_wt for a minibatch: the demonstrations'
/// start states, each with weight 1 / |batch|, or P0 under [`LearnerStart::Global`].
fn learner_start_distribution(task: &Task, batch: &[usize], start: LearnerStart) -> Vec<f64> {
    let mdp = &task.mdp;
    let mut batch_start = vec![0.0; mdp.n_states()];
    for &i in batch {
        let s0 = task.demos[i]
            .start_state()
            .expect("demonstrations are not empty");
        batch_start[s0] += 1.0 / batch.len() as f64;
    }
    if start == LearnerStart::Global {
        batch_start.copy_from_slice(mdp.start());
    }
    batch_start
}

/// mu_Xi_t: the mean of the minibatch's mu_xi.
fn minibatch_features(task: &Task, batch: &[usize]) -> Vec<f64> {
    let mut mu_demos = vec![0.0; task.mdp.n_features()];
    for &i in batch {
        for (m, x) in mu_demos.iter_mut().zip(&task.demo_features[i]) {
            *m += x / batch.len() as f64;
        }
    }
    mu_demos
}

/// The learner's gradient g = c (mu_demos - mu_learner), c the normalisation's factor (the
/// bare difference under [`Normalise::None`]).
fn gradient(task: &Task, config: &TrainConfig, mu_demos: &[f64], mu_learner: &[f64]) -> Vec<f64> {
    let diff = mu_demos.iter().zip(mu_learner).map(|(d, l)| d - l);
    match config.normalise {
        Normalise::None => diff.collect(),
        Normalise::Discount => {
            let c = config.normalise.factor(task.mdp.gamma());
            diff.map(|g| c * g).collect()
        }
    }
}

/// Both errors of the learner's mu against the expert's, times the normalisation's factor
/// (the errors of the normalised mu's: both metrics are linear in a common factor on mu) and
/// `error_scale`; at the defaults both factors are 1 and the products exact.
fn record_errors(history: &mut History, task: &Task, config: &TrainConfig, mu: &[f64]) {
    let c = config.normalise.factor(task.mdp.gamma());
    let scale = config.error_scale;
    history
        .feature_error
        .push(feature_error(mu, &task.expert_features) * c * scale);
    history
        .reward_error
        .push(reward_error(&task.true_weights, &task.expert_features, mu) * c * scale);
}
