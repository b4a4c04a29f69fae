//! One experiment: an environment variant, several strategies, many learner initialisations.
//! Every strategy sees the same w0 for the same seed index (paired comparisons).

use anyhow::{Context, bail};
use rayon::prelude::*;

use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::{LearningRate, SoftVi, SoftViParams};
use ilirl_core::seed;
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
    /// Monte-Carlo rollouts for the learner's feature expectation (exact when `None`).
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
            let s = Strategy::parse(name.trim())?;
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
            Some(n) => FeatureEstimate::MonteCarlo { rollouts: n },
        };
        let soft_vi = SoftViParams {
            tol: self.tol,
            ..SoftViParams::default()
        }
        .check()
        .context("--tol")?;
        let n_demos = match env {
            EnvName::Hanoi => ilirl_core::mdp::hanoi::N_STATES,
            EnvName::Robot => 1000,
            _ => ilirl_core::mdp::grid::demo_starts().len(),
        };
        let per_history = (n_demos as u64 + 1) * 2 * 8 + n_demos as u64 * 24 + 256;
        let bytes = per_history
            .saturating_mul(self.seeds as u64)
            .saturating_mul(strategies.len() as u64);
        if bytes > MEMORY_LIMIT_BYTES {
            bail!(
                "--seeds {} with {} strategies needs ~{:.1} GiB of results, more than the {} GiB limit; use fewer seeds",
                self.seeds,
                strategies.len(),
                bytes as f64 / (1u64 << 30) as f64,
                MEMORY_LIMIT_BYTES >> 30
            );
        }
        Ok(Experiment {
            env,
            variant: Variant {
                suboptimal: self.suboptimal,
                slip: self.slip,
            },
            strategies,
            seeds: self.seeds,
            seed_range: 0..self.seeds,
            seed: self.seed,
            train: TrainConfig {
                soft_vi,
                estimate,
                rate: LearningRate::InverseT,
                learner_start: self.learner_start,
                keep_weights: self.keep_weights,
            },
        })
    }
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
    pub seed: u64,
    pub train: TrainConfig,
}

impl Experiment {
    pub fn soft_vi(&self) -> SoftVi {
        self.train.soft_vi
    }
    /// Training runs this experiment makes.
    pub fn n_runs(&self) -> usize {
        self.seed_range.len() * self.strategies.len()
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

pub use ilirl_core::teach::initial_weights;

/// Run an experiment; `tick` is called once per finished training run (from worker threads).
pub fn run(experiment: &Experiment, tick: &(dyn Fn() + Sync)) -> anyhow::Result<ExperimentResult> {
    let task = build_task(
        experiment.env,
        experiment.variant,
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
    let jobs: Vec<(usize, usize)> = (0..experiment.strategies.len())
        .flat_map(|k| experiment.seed_range.clone().map(move |i| (k, i)))
        .collect();
    let d = task.mdp.n_features();
    let histories: Vec<History> = jobs
        .par_iter()
        .map(|&(k, i)| {
            let strategy = experiment.strategies[k];
            let w0 = initial_weights(experiment.seed, i, d);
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
