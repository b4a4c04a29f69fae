//! One experiment: an environment variant, several strategies, many learner initialisations.
//! Every strategy sees the same w0 for the same seed index (paired comparisons).

use anyhow::{Context, bail};
use rayon::prelude::*;

use ilirl_core::env::{Choices, EnvName, Variant, build_task_with};
use ilirl_core::irl::{LearningRate, SoftVi, SoftViParams};
use ilirl_core::seed;
use ilirl_core::teach::train::MAX_MC_ROLLOUTS;
use ilirl_core::teach::{
    FeatureEstimate, History, LearnerStart, Strategy, Task, TrainConfig, train,
};

/// Results kept in memory may not exceed this (the per-seed histories).
pub const MEMORY_LIMIT_BYTES: u64 = 8 << 30;

/// Unchecked experiment settings, as they come from the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentParams {
    pub env: String,
    pub strategies: Vec<String>,
    /// Learner initialisations w0 ~ U[-1, 1]^d, one per seed index.
    pub seeds: usize,
    /// The run seed every random stream derives from.
    pub seed: u64,
    /// Fraction of random actions in the demonstrations.
    pub suboptimal: f64,
    /// Probability of a random transition, for teacher and learner.
    pub slip: f64,
    /// Monte-Carlo rollouts for the learner's feature expectation (exact when `None`), 1 to
    /// `MAX_MC_ROLLOUTS` (10^6).
    pub mc_rollouts: Option<usize>,
    /// Soft value iteration tolerance (bound on the value error).
    pub tol: f64,
    pub learner_start: LearnerStart,
    /// Keep every w_t of seed index 0 (for recordings of the learned reward).
    pub keep_weights: bool,
}

impl ExperimentParams {
    /// The defaults: grid 1, random teacher, 200 seeds, seed 0.
    pub fn new(env: &str) -> Self {
        ExperimentParams {
            env: env.to_string(),
            strategies: vec!["random".into()],
            seeds: 200,
            seed: 0,
            suboptimal: 0.0,
            slip: 0.0,
            mc_rollouts: None,
            tol: DEFAULT_TOL,
            learner_start: LearnerStart::default(),
            keep_weights: false,
        }
    }

    /// Validate everything before any work starts.
    pub fn check(self) -> anyhow::Result<Experiment> {
        let env = EnvName::parse(&self.env)?;
        self.check_for(env)
    }

    /// Validate for `env` (ignoring `self.env`): how the robot pipeline, whose task comes from
    /// recordings, gets an [`Experiment`].
    pub fn check_for(self, env: EnvName) -> anyhow::Result<Experiment> {
        if self.strategies.is_empty() {
            bail!("no strategy given; pass e.g. --strategies random,r-cirl");
        }
        let mut strategies = Vec::new();
        for name in &self.strategies {
            let s = Strategy::parse(name.trim()).context("--strategies")?;
            if strategies.contains(&s) {
                bail!("strategy {name:?} is listed twice");
            }
            strategies.push(s);
        }
        if self.seeds == 0 {
            bail!("--seeds must be at least 1");
        }
        for (flag, p) in [("--suboptimal", self.suboptimal), ("--slip", self.slip)] {
            if !(0.0..=1.0).contains(&p) {
                bail!("{flag} must be a probability in [0, 1], got {p}");
            }
        }
        let estimate = match self.mc_rollouts {
            None => FeatureEstimate::Exact,
            Some(0) => bail!("--mc-rollouts must be at least 1"),
            Some(n) if n > MAX_MC_ROLLOUTS => bail!(
                "--mc-rollouts must be at most {MAX_MC_ROLLOUTS} (10^6), got {n}; omit it for the exact feature expectation"
            ),
            Some(n) => FeatureEstimate::MonteCarlo { rollouts: n },
        };
        let soft_vi = SoftViParams {
            tol: self.tol,
            ..SoftViParams::default()
        }
        .check()
        .context("--tol")?;
        check_results_memory(expected_demos(env), self.seeds, strategies.len())?;
        Ok(Experiment {
            env,
            variant: Variant {
                suboptimal: self.suboptimal,
                slip: self.slip,
            },
            strategies,
            seeds: self.seeds,
            seed_range: 0..self.seeds,
            choices: Choices::default(),
            w0_range: ilirl_core::teach::DEFAULT_W0_RANGE,
            seed: self.seed,
            train: TrainConfig {
                soft_vi,
                estimate,
                rate: LearningRate::InverseT,
                learner_start: self.learner_start,
                keep_weights: self.keep_weights,
                ..TrainConfig::default()
            },
        })
    }
}

/// Demonstrations a task of `env` has, for the results-memory estimate before it is built (the
/// robot's come from recordings: 1000 is assumed, and [`run_on_task`] checks the real count).
fn expected_demos(env: EnvName) -> usize {
    match env {
        EnvName::Hanoi => ilirl_core::mdp::hanoi::N_STATES,
        EnvName::Robot => 1000,
        _ => ilirl_core::mdp::grid::demo_starts().len(),
    }
}

/// Bytes of results (the per-seed histories) of `seeds` training runs for each of
/// `strategies` on a pool of `n_demos` demonstrations: two errors per step, the
/// demonstrations taken and the rest of a history (saturating: never wraps).
pub fn results_bytes(n_demos: usize, seeds: usize, strategies: usize) -> u64 {
    let n = n_demos as u64;
    let per_history = n
        .saturating_add(1)
        .saturating_mul(2 * 8)
        .saturating_add(n.saturating_mul(24))
        .saturating_add(256);
    per_history
        .saturating_mul(seeds as u64)
        .saturating_mul(strategies as u64)
}

/// An error naming `--seeds` when [`results_bytes`] exceed [`MEMORY_LIMIT_BYTES`].
pub fn check_results_memory(n_demos: usize, seeds: usize, strategies: usize) -> anyhow::Result<()> {
    let bytes = results_bytes(n_demos, seeds, strategies);
    if bytes > MEMORY_LIMIT_BYTES {
        bail!(
            "--seeds {seeds} with {strategies} strategies and {n_demos} demonstrations needs ~{:.1} GiB of results, more than the {} GiB limit; use fewer seeds",
            bytes as f64 / (1u64 << 30) as f64,
            MEMORY_LIMIT_BYTES >> 30
        );
    }
    Ok(())
}

/// Default soft value iteration tolerance of the experiments: a value error of 1e-7, i.e. the
/// conventional stopping rule ||V_{k+1} - V_k||_inf <= 1e-8 at gamma = 0.9.
pub const DEFAULT_TOL: f64 = 1e-7;

/// A validated experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    pub env: EnvName,
    pub variant: Variant,
    pub strategies: Vec<Strategy>,
    /// Seeds of the whole sweep.
    pub seeds: usize,
    /// The seed indices this run trains (all of `0..seeds` unless it is a shard).
    pub seed_range: std::ops::Range<usize>,
    /// The task's choices the paper leaves open (features, expert, ||w*||_1, horizon,
    /// demonstrations; default: the paper run's).
    pub choices: Choices,
    /// w0 ~ U[-a, a]^d (default a = 1).
    pub w0_range: f64,
    pub seed: u64,
    pub train: TrainConfig,
}

impl Experiment {
    pub fn soft_vi(&self) -> SoftVi {
        self.train.soft_vi
    }
    /// Training runs this experiment makes.
    pub fn n_runs(&self) -> usize {
        self.seed_range.len().saturating_mul(self.strategies.len())
    }
    /// Estimated bytes of this run's results ([`results_bytes`]; the robot's task assumed to
    /// have 1000 demonstrations).
    pub fn results_bytes(&self) -> u64 {
        results_bytes(
            expected_demos(self.env),
            self.seed_range.len(),
            self.strategies.len(),
        )
    }
}

/// Per-strategy histories, in seed order.
#[derive(Debug, Clone)]
pub struct StrategyRuns {
    pub strategy: Strategy,
    pub histories: Vec<History>,
}

/// Everything an experiment produced.
#[derive(Debug, Clone)]
pub struct ExperimentResult {
    pub experiment: Experiment,
    pub task: Task,
    pub runs: Vec<StrategyRuns>,
}

impl ExperimentResult {
    pub fn runs_of(&self, strategy: Strategy) -> Option<&StrategyRuns> {
        self.runs.iter().find(|r| r.strategy == strategy)
    }
}

pub use ilirl_core::teach::{initial_weights, initial_weights_in};

/// Run an experiment; `tick` is called once per finished training run (from worker threads).
pub fn run(experiment: &Experiment, tick: &(dyn Fn() + Sync)) -> anyhow::Result<ExperimentResult> {
    let task = build_task_with(
        experiment.env,
        experiment.variant,
        &experiment.choices,
        experiment.soft_vi(),
        experiment.seed,
    )?;
    run_on_task(experiment, task, tick)
}

/// Run an experiment on a given task (the robot's, built from recordings).
pub fn run_on_task(
    experiment: &Experiment,
    task: Task,
    tick: &(dyn Fn() + Sync),
) -> anyhow::Result<ExperimentResult> {
    // The task's real pool size (a robot recording's can exceed the estimate checked first).
    check_results_memory(
        task.n_demos(),
        experiment.seed_range.len(),
        experiment.strategies.len(),
    )?;
    let jobs: Vec<(usize, usize)> = (0..experiment.strategies.len())
        .flat_map(|k| experiment.seed_range.clone().map(move |i| (k, i)))
        .collect();
    let d = task.mdp.n_features();
    let histories: Vec<History> = jobs
        .par_iter()
        .map(|&(k, i)| {
            let strategy = experiment.strategies[k];
            let w0 = initial_weights_in(experiment.seed, i, d, experiment.w0_range)?;
            let mut order = seed::stream(experiment.seed, "order", i as u64);
            let mut rollouts = seed::stream(experiment.seed, "rollouts", i as u64);
            let h = train(
                &task,
                strategy,
                w0,
                &experiment.train,
                &mut order,
                &mut rollouts,
            )
            .with_context(|| {
                format!(
                    "{} on {}, seed index {i}",
                    strategy.name(),
                    experiment.env.name()
                )
            });
            tick();
            h
        })
        .collect::<anyhow::Result<_>>()?;
    let mut histories = histories.into_iter();
    let runs = experiment
        .strategies
        .iter()
        .map(|&strategy| StrategyRuns {
            strategy,
            histories: histories
                .by_ref()
                .take(experiment.seed_range.len())
                .collect(),
        })
        .collect();
    Ok(ExperimentResult {
        experiment: experiment.clone(),
        task,
        runs,
    })
}
