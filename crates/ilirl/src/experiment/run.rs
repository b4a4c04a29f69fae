//! One experiment: an environment variant, several strategies, many learner initialisations.
//! Every strategy sees the same w0 for the same seed index (paired comparisons).

use anyhow::{Context, bail};
use rayon::prelude::*;

use std::path::{Path, PathBuf};

use ilirl_core::env::{Choices, CustomMdp, EnvName, Variant, build_custom_task, build_task_with};
use ilirl_core::irl::{Optimizer, SoftVi, SoftViParams};
use ilirl_core::seed;
use ilirl_core::teach::train::MAX_MC_ROLLOUTS;
use ilirl_core::teach::{
    FeatureEstimate, History, LearnerStart, Strategy, Task, TrainConfig, train,
};
use ilirl_io::mdp_json;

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
    /// Further choices as spec text (`normalise = "discount"`, one per line, the keys of
    /// [`super::spec::AXES`] but env, learner_start, suboptimal, slip and mc_rollouts, which
    /// are fields here); empty for the defaults.
    pub choices: String,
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
            choices: String::new(),
        }
    }

    /// Validate everything before any work starts. `env` is grid1, grid2, grid3, hanoi or
    /// the path of an MDP JSON file (a name ending in `.json`).
    pub fn check(self) -> anyhow::Result<Experiment> {
        if is_mdp_file(&self.env) {
            let path = PathBuf::from(&self.env);
            let mut e = self.check_for(EnvName::Custom)?;
            e.env_file = Some(path);
            return Ok(e);
        }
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
        let cell = if self.choices.is_empty() {
            None
        } else {
            Some(choices_cell(&self.choices)?)
        };
        let choices = cell.as_ref().map_or_else(Choices::default, |c| c.choices);
        check_results_memory(expected_demos(env, &choices), self.seeds, strategies.len())?;
        let mut experiment = Experiment {
            env,
            variant: Variant {
                suboptimal: self.suboptimal,
                slip: self.slip,
            },
            strategies,
            seeds: self.seeds,
            seed_range: 0..self.seeds,
            env_file: None,
            choices: Choices::default(),
            w0_range: ilirl_core::teach::DEFAULT_W0_RANGE,
            seed: self.seed,
            train: TrainConfig {
                soft_vi,
                estimate,
                rate: Optimizer::InverseT,
                learner_start: self.learner_start,
                keep_weights: self.keep_weights,
                ..TrainConfig::default()
            },
        };
        if let Some(cell) = &cell {
            apply_cell(&mut experiment, cell);
        }
        Ok(experiment)
    }
}

/// The cell of an [`ExperimentParams::choices`] text, refusing the keys that are fields.
fn choices_cell(text: &str) -> anyhow::Result<super::spec::Cell> {
    let spec = super::spec::parse(text).map_err(|e| anyhow::anyhow!("choices: {e}"))?;
    for (axis, _) in &spec.set {
        if ["env", "learner_start", "suboptimal", "slip", "mc_rollouts"].contains(&axis.as_str()) {
            bail!("choices: {axis} is a setting of its own here, not a choice");
        }
    }
    let Some(cell) = spec.single_cell() else {
        bail!(
            "choices: expected single choices, got axes making {} cells",
            spec.cells.len()
        );
    };
    cell.optimizer.check().context("choices: optimizer")?;
    Ok(cell.clone())
}

/// Set the task and training choices of `cell` (features, expert, ||w*||_1, horizon,
/// demonstrations; w0 range; optimiser, normalisation, error scale) on `e`.
pub fn apply_cell(e: &mut Experiment, cell: &super::spec::Cell) {
    e.choices = cell.choices;
    e.w0_range = cell.w0_range;
    e.train.rate = cell.optimizer;
    e.train.normalise = cell.normalise;
    e.train.error_scale = cell.error_scale;
}

/// Whether an `env` names an MDP JSON file rather than a built-in environment.
pub fn is_mdp_file(env: &str) -> bool {
    env.ends_with(".json")
}

/// Demonstrations a task of `env` has, for the results-memory estimate before it is built (the
/// robot's and a file's are not known yet: 1000 is assumed, and [`run_on_task`] checks the
/// real count).
fn expected_demos(env: EnvName, choices: &Choices) -> usize {
    use ilirl_core::env::DemoStarts;
    match (env, choices.demos) {
        (EnvName::Robot | EnvName::Custom, _) => 1000,
        (_, DemoStarts::Lattice { count } | DemoStarts::Random { count }) => count,
        (EnvName::Hanoi, DemoStarts::Standard) => ilirl_core::mdp::hanoi::N_STATES,
        (_, DemoStarts::Standard) => ilirl_core::mdp::grid::demo_starts().len(),
    }
}

/// Read the MDP JSON file at `path` as a custom task's MDP; errors name the file.
pub fn read_custom_mdp(path: &Path) -> anyhow::Result<CustomMdp> {
    let parsed = mdp_json::read_file(path, mdp_json::MemoryBudget::default())?;
    let Some(true_weights) = parsed.true_weights else {
        bail!(
            "{}: the file has no true_weights; the teachers R-CIRL, P-CIRL, anti-R, anti-P and \
             omniscient rank demonstrations by w*, and the reward error (reported for every \
             strategy) is measured under it: add \"true_weights\": [d numbers]",
            path.display()
        );
    };
    Ok(CustomMdp {
        mdp: parsed.mdp,
        horizon: parsed.horizon,
        true_weights,
        demonstrations: parsed.demonstrations,
    })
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
    /// The MDP JSON file of an [`EnvName::Custom`] experiment.
    pub env_file: Option<PathBuf>,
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
    /// The environment as results name it: grid1, grid2, grid3, hanoi, robot, or the MDP
    /// file's path.
    pub fn env_label(&self) -> String {
        match &self.env_file {
            Some(path) => path.display().to_string(),
            None => self.env.name().to_string(),
        }
    }
    /// Build this experiment's task (a file's is read and checked first; errors name it).
    pub fn build_task(&self) -> anyhow::Result<Task> {
        match &self.env_file {
            Some(path) => {
                let custom = read_custom_mdp(path)?;
                build_custom_task(
                    custom,
                    self.variant,
                    &self.choices,
                    self.soft_vi(),
                    self.seed,
                )
                .with_context(|| format!("{}: cannot build the task", path.display()))
            }
            None => Ok(build_task_with(
                self.env,
                self.variant,
                &self.choices,
                self.soft_vi(),
                self.seed,
            )?),
        }
    }
    /// Training runs this experiment makes.
    pub fn n_runs(&self) -> usize {
        self.seed_range.len().saturating_mul(self.strategies.len())
    }
    /// Estimated bytes of this run's results ([`results_bytes`]; the robot's task assumed to
    /// have 1000 demonstrations).
    pub fn results_bytes(&self) -> u64 {
        results_bytes(
            expected_demos(self.env, &self.choices),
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
    let task = experiment.build_task()?;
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
                    experiment.env_label()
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
