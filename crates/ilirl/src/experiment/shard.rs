//! Seed sweeps split into shards and joined again, exactly.
//!
//! Shard `K/N` of a sweep of `S` seeds runs the seed indices `floor(K S / N) ..
//! floor((K + 1) S / N)`: contiguous blocks whose sizes differ by at most one, covering every
//! seed once. A seed index gets the same w0, random orders and rollouts in a shard as in an
//! unsharded run (every random stream is named by the run seed and the seed index), so a
//! shard's histories are the unsharded run's, bit for bit.
//!
//! A shard writes a [`Part`]: every per-seed curve and choice the summary, the tables and the
//! recording are built from, plus a [`Fingerprint`] of the command. [`join`] checks that the
//! parts are one sweep's, complete and without duplicates, rebuilds the per-seed histories in
//! seed order and hands them to the same code as an unsharded run: the merged summary is
//! byte-identical to the unsharded one by construction (a test and CI check it).
//!
//! Slurm (or any scheduler) places the shards; this module only splits and joins.

use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use super::run::{Experiment, ExperimentParams, ExperimentResult, StrategyRuns};
use ilirl_core::env::EnvName;
use ilirl_core::teach::{History, LearnerStart, Strategy, Task};

/// The format tag of a part file.
pub const PART_FORMAT: &str = "ilirl-part/1";

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// `K/N` with `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("expected K/N (e.g. 3/8), got {text:?}"))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("shard number {k:?} is not a non-negative integer"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard count {n:?} is not a positive integer"))?;
        if count == 0 {
            return Err("the shard count must be at least 1".into());
        }
        if index >= count {
            return Err(format!(
                "shard {index}/{count}: the shard number must be below the count (0..={})",
                count - 1
            ));
        }
        Ok(Shard { index, count })
    }

    /// The seed indices this shard runs out of `seeds`.
    pub fn seed_range(&self, seeds: usize) -> Range<usize> {
        let at = |k: usize| (seeds as u128 * k as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// `shard 3/8: seeds 75..99` (inclusive, as a person reads it).
    pub fn describe(&self, seeds: usize) -> String {
        let r = self.seed_range(seeds);
        if r.is_empty() {
            format!("shard {}/{}: no seeds", self.index, self.count)
        } else {
            format!(
                "shard {}/{}: seeds {}..{}",
                self.index,
                self.count,
                r.start,
                r.end - 1
            )
        }
    }
}

/// What identifies one sweep: parts with equal fingerprints can be joined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fingerprint {
    /// `experiment` or `paper`.
    pub command: String,
    pub ilirl_version: String,
    /// The run seed.
    pub seed: u64,
    /// Seeds of the whole sweep.
    pub seeds: usize,
    /// Shards of the sweep.
    pub shards: usize,
    /// Whether the learned weights of seed index 0 are kept (for `--out`).
    pub keep_weights: bool,
    /// Every experiment's settings, in run order.
    pub experiments: Vec<PartParams>,
    /// The command's settings as an unsharded run logs them into its recording.
    pub properties: String,
}

/// [`ExperimentParams`] as stored in a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartParams {
    pub env: String,
    pub strategies: Vec<String>,
    pub suboptimal: f64,
    pub slip: f64,
    pub mc_rollouts: Option<usize>,
    pub tol: f64,
    /// `minibatch` or `global`.
    pub learner_start: String,
    /// Further choices as spec text ([`ExperimentParams::choices`]); absent for the defaults.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub choices: String,
}

impl PartParams {
    fn of(p: &ExperimentParams) -> PartParams {
        PartParams {
            env: p.env.clone(),
            strategies: p.strategies.clone(),
            suboptimal: p.suboptimal,
            slip: p.slip,
            mc_rollouts: p.mc_rollouts,
            tol: p.tol,
            learner_start: p.learner_start.name().to_string(),
            choices: p.choices.clone(),
        }
    }

    pub fn to_params(&self, f: &Fingerprint) -> anyhow::Result<ExperimentParams> {
        let learner_start = LearnerStart::parse(&self.learner_start).with_context(|| {
            format!(
                "learner_start {:?} is neither minibatch nor global",
                self.learner_start
            )
        })?;
        Ok(ExperimentParams {
            env: self.env.clone(),
            strategies: self.strategies.clone(),
            seeds: f.seeds,
            seed: f.seed,
            suboptimal: self.suboptimal,
            slip: self.slip,
            mc_rollouts: self.mc_rollouts,
            tol: self.tol,
            learner_start,
            keep_weights: f.keep_weights,
            choices: self.choices.clone(),
        })
    }
}

impl Fingerprint {
    pub fn new(
        command: &str,
        seed: u64,
        seeds: usize,
        shards: usize,
        keep_weights: bool,
        experiments: &[ExperimentParams],
    ) -> Fingerprint {
        Fingerprint {
            command: command.to_string(),
            ilirl_version: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            seeds,
            shards,
            keep_weights,
            experiments: experiments.iter().map(PartParams::of).collect(),
            properties: String::new(),
        }
    }
}

/// One shard's results: the per-seed histories of every experiment it ran.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Part {
    /// [`PART_FORMAT`].
    pub format: String,
    pub fingerprint: Fingerprint,
    pub shard: usize,
    /// The seed indices this part holds, `[start, end)`.
    pub seed_range: [usize; 2],
    /// One per experiment of the fingerprint, in the same order.
    pub experiments: Vec<PartExperiment>,
    /// A robot shard's run outside the seeds (the GMM, the MDP, and in the shard holding seed
    /// index 0 the rollouts of seed 0's learners), as its summary JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<RobotPart>,
    /// The file it was read from ([`Part::read`]), for the errors of the join.
    #[serde(skip)]
    source: Option<PathBuf>,
}

/// What a robot shard adds to its part.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RobotPart {
    pub n_demos: usize,
    pub horizon: usize,
    /// The shard's robot summary JSON (its `experiment` and `final_errors` are replaced when
    /// the parts are joined).
    pub summary: serde_json::Value,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartExperiment {
    /// One per strategy of the experiment, in the same order.
    pub runs: Vec<PartRuns>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartRuns {
    pub strategy: String,
    /// One per seed index of the part, in seed order.
    pub histories: Vec<PartHistory>,
}

/// What a summary, its tables and its recording read of a [`History`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartHistory {
    pub feature_error: Vec<f64>,
    pub reward_error: Vec<f64>,
    pub taken: Vec<Vec<usize>>,
    pub lambda: Vec<f64>,
    /// w_0 .. w_T, kept for seed index 0 only (the recording's learned reward).
    pub weights: Vec<Vec<f64>>,
    pub final_weights: Vec<f64>,
}

impl PartHistory {
    fn of(h: &History, seed_index: usize) -> PartHistory {
        PartHistory {
            feature_error: h.feature_error.clone(),
            reward_error: h.reward_error.clone(),
            taken: h.taken.clone(),
            lambda: h.lambda.clone(),
            weights: if seed_index == 0 {
                h.weights.clone()
            } else {
                Vec::new()
            },
            final_weights: h.final_weights.clone(),
        }
    }

    fn into_history(self) -> History {
        History {
            feature_error: self.feature_error,
            reward_error: self.reward_error,
            taken: self.taken,
            lambda: self.lambda,
            weights: self.weights,
            final_weights: self.final_weights,
            solver_work: Default::default(),
        }
    }
}

impl Part {
    /// The part of `shard` from its experiments' results (each ran `shard`'s seeds).
    pub fn new(fingerprint: Fingerprint, shard: Shard, results: &[ExperimentResult]) -> Part {
        let range = shard.seed_range(fingerprint.seeds);
        Part {
            format: PART_FORMAT.to_string(),
            fingerprint,
            shard: shard.index,
            seed_range: [range.start, range.end],
            experiments: results
                .iter()
                .map(|r| PartExperiment {
                    runs: r
                        .runs
                        .iter()
                        .map(|runs| PartRuns {
                            strategy: runs.strategy.name(),
                            histories: runs
                                .histories
                                .iter()
                                .zip(range.clone())
                                .map(|(h, i)| PartHistory::of(h, i))
                                .collect(),
                        })
                        .collect(),
                })
                .collect(),
            robot: None,
            source: None,
        }
    }

    /// Read and check one part file.
    pub fn read(path: &Path) -> anyhow::Result<Part> {
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read part {}", path.display()))?;
        let mut part: Part = serde_json::from_slice(&bytes)
            .with_context(|| format!("{} is not an ilirl part file", path.display()))?;
        if part.format != PART_FORMAT {
            bail!(
                "{}: format {:?}, expected {PART_FORMAT:?} (written by another ilirl version?)",
                path.display(),
                part.format
            );
        }
        part.check_shape()
            .with_context(|| format!("{} is inconsistent", path.display()))?;
        part.source = Some(path.to_path_buf());
        Ok(part)
    }

    /// The part's file, or its shard when it was not read from one.
    fn origin(&self) -> String {
        match &self.source {
            Some(path) => path.display().to_string(),
            None => format!("shard {}/{}", self.shard, self.fingerprint.shards),
        }
    }

    /// The part's own consistency: its fingerprint's settings are ones the commands accept
    /// (the seeds within the memory limit), its range is its shard's, and every experiment and
    /// strategy holds one history per seed of the range, each a training run's shape. Nothing
    /// is allocated by the numbers of the file before they are checked.
    fn check_shape(&self) -> anyhow::Result<()> {
        let f = &self.fingerprint;
        if f.shards == 0 || self.shard >= f.shards {
            bail!("shard {} of {} does not exist", self.shard, f.shards);
        }
        for p in &f.experiments {
            let params = p.to_params(f).with_context(|| p.env.clone())?;
            let checked = if f.command == "robot" {
                params.check_for(EnvName::Robot)
            } else {
                params.check()
            };
            checked.with_context(|| format!("{}: the settings of the sweep", p.env))?;
        }
        let range = Shard {
            index: self.shard,
            count: f.shards,
        }
        .seed_range(f.seeds);
        if self.seed_range != [range.start, range.end] {
            bail!(
                "seed range {:?} is not shard {}/{}'s {:?}",
                self.seed_range,
                self.shard,
                f.shards,
                range
            );
        }
        if self.experiments.len() != f.experiments.len() {
            bail!(
                "{} experiments, the fingerprint lists {}",
                self.experiments.len(),
                f.experiments.len()
            );
        }
        for (e, p) in self.experiments.iter().zip(&f.experiments) {
            let names: Vec<&str> = e.runs.iter().map(|r| r.strategy.as_str()).collect();
            let expected: Vec<String> = p
                .strategies
                .iter()
                .map(|s| Strategy::parse(s.trim()).map_or_else(|_| s.clone(), |s| s.name()))
                .collect();
            if names != expected {
                bail!("{}: strategies {names:?}, expected {expected:?}", p.env);
            }
            for r in &e.runs {
                if r.histories.len() != range.len() {
                    bail!(
                        "{} {}: {} histories for {} seeds",
                        p.env,
                        r.strategy,
                        r.histories.len(),
                        range.len()
                    );
                }
                let self_paced =
                    matches!(Strategy::parse(&r.strategy), Ok(Strategy::SelfPaced { .. }));
                for (h, seed) in r.histories.iter().zip(range.clone()) {
                    let kept = f.keep_weights && seed == 0;
                    let pool = self.robot.as_ref().map(|robot| robot.n_demos);
                    if let Some(problem) = h.shape_problem(self_paced, kept, pool) {
                        bail!("{} {}, seed index {seed}: {problem}", p.env, r.strategy);
                    }
                }
            }
        }
        Ok(())
    }

    /// Every history of experiment `k` against its task: the demonstrations taken are the
    /// task's, the weights have its number of features. An error names the part's file.
    fn check_against(&self, k: usize, task: &Task) -> anyhow::Result<()> {
        let (n_demos, n_features) = (task.n_demos(), task.mdp.n_features());
        let (Some(e), Some(p)) = (self.experiments.get(k), self.fingerprint.experiments.get(k))
        else {
            bail!("{}: no experiment {k}", self.origin());
        };
        for r in &e.runs {
            for (j, h) in r.histories.iter().enumerate() {
                if let Some(problem) = h.task_problem(n_demos, n_features) {
                    bail!(
                        "{}: {} {}, seed index {}: {problem}",
                        self.origin(),
                        p.env,
                        r.strategy,
                        self.seed_range[0].saturating_add(j)
                    );
                }
            }
        }
        Ok(())
    }
}

impl PartHistory {
    /// What makes this history not the shape of a training run's, if anything: one error of
    /// each kind per step and one at the end, SPIRL's lambda at each step (no lambda for the
    /// other strategies), w_0 .. w_T for seed index 0 of a run keeping weights (`kept`) and
    /// none otherwise, every weight vector of one length, and (when the pool's size is known)
    /// at most one step per demonstration, on demonstrations of the pool.
    fn shape_problem(
        &self,
        self_paced: bool,
        kept: bool,
        n_demos: Option<usize>,
    ) -> Option<String> {
        let steps = self.taken.len();
        if self.feature_error.len() != steps.saturating_add(1) {
            return Some(format!(
                "{} feature errors for {steps} steps (expected one more than the steps)",
                self.feature_error.len()
            ));
        }
        if self.reward_error.len() != self.feature_error.len() {
            return Some(format!(
                "{} reward errors and {} feature errors",
                self.reward_error.len(),
                self.feature_error.len()
            ));
        }
        let lambdas = if self_paced { steps } else { 0 };
        if self.lambda.len() != lambdas {
            return Some(format!(
                "{} lambda values for {steps} steps (expected {lambdas})",
                self.lambda.len()
            ));
        }
        let weights = if kept { steps.saturating_add(1) } else { 0 };
        if self.weights.len() != weights {
            return Some(format!(
                "{} weight vectors for {steps} steps (expected {weights})",
                self.weights.len()
            ));
        }
        if let Some(w) = self
            .weights
            .iter()
            .find(|w| w.len() != self.final_weights.len())
        {
            return Some(format!(
                "a weight vector of {} numbers, the final weights have {}",
                w.len(),
                self.final_weights.len()
            ));
        }
        n_demos.and_then(|n| self.demos_problem(n))
    }

    /// What does not fit a task of `n_demos` demonstrations and `n_features` features.
    fn task_problem(&self, n_demos: usize, n_features: usize) -> Option<String> {
        if self.final_weights.len() != n_features {
            return Some(format!(
                "final weights of {} numbers, the task has {n_features} features",
                self.final_weights.len()
            ));
        }
        if let Some(w) = self.weights.iter().find(|w| w.len() != n_features) {
            return Some(format!(
                "a weight vector of {} numbers, the task has {n_features} features",
                w.len()
            ));
        }
        self.demos_problem(n_demos)
    }

    /// Steps beyond one per demonstration, or a taken index outside the pool of `n_demos`.
    fn demos_problem(&self, n_demos: usize) -> Option<String> {
        if self.taken.len() > n_demos {
            return Some(format!(
                "{} steps, more than the {n_demos} demonstrations",
                self.taken.len()
            ));
        }
        self.taken.iter().enumerate().find_map(|(t, batch)| {
            batch.iter().find(|&&i| i >= n_demos).map(|i| {
                format!(
                    "step {t} took demonstration {i}, not one of the {n_demos} demonstrations \
                     (0..={})",
                    n_demos.saturating_sub(1)
                )
            })
        })
    }
}

/// A joined sweep: the fingerprint and every experiment's result over all seeds.
pub struct Joined {
    pub fingerprint: Fingerprint,
    pub results: Vec<ExperimentResult>,
}

/// Join the parts at `paths` (any order): one sweep's, every shard exactly once. Errors name
/// the files and the missing shard numbers; nothing is joined unless all is well.
pub fn join_parts(paths: &[PathBuf]) -> anyhow::Result<(Fingerprint, Vec<Part>)> {
    if paths.is_empty() {
        bail!("no part files given");
    }
    let mut parts = Vec::with_capacity(paths.len());
    for path in paths {
        parts.push((path.clone(), Part::read(path)?));
    }
    let (first_path, first) = &parts[0];
    let fingerprint = first.fingerprint.clone();
    for (path, p) in &parts[1..] {
        if p.fingerprint != fingerprint {
            bail!(
                "{} and {} are parts of different sweeps ({}); merge only the parts of one run",
                first_path.display(),
                path.display(),
                difference(&fingerprint, &p.fingerprint)
            );
        }
    }
    // (shard, position in `parts`), in shard order: nothing is sized by the shard count,
    // which only the fingerprint states (a shard count above the seeds is valid: its shards
    // past the seeds hold none).
    let mut order: Vec<(usize, usize)> = parts
        .iter()
        .enumerate()
        .map(|(k, (_, p))| (p.shard, k))
        .collect();
    order.sort_unstable();
    if let Some(w) = order.windows(2).find(|w| w[0].0 == w[1].0) {
        bail!(
            "shard {} appears twice: {} and {}",
            w[0].0,
            parts[w[0].1].0.display(),
            parts[w[1].1].0.display()
        );
    }
    if let Some(&(shard, k)) = order.iter().find(|(shard, _)| *shard >= fingerprint.shards) {
        bail!("{}: shard {shard} out of range", parts[k].0.display());
    }
    let n_missing = fingerprint.shards - order.len();
    if n_missing > 0 {
        /// Missing shard numbers listed at most.
        const LISTED: usize = 20;
        let mut present = order.iter().map(|&(shard, _)| shard).peekable();
        let mut missing: Vec<String> = Vec::new();
        for k in 0..fingerprint.shards {
            if present.next_if_eq(&k).is_none() {
                missing.push(k.to_string());
                if missing.len() == LISTED {
                    break;
                }
            }
        }
        if n_missing > LISTED {
            missing.push(format!("... ({n_missing} in all)"));
        }
        let given: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        bail!(
            "missing shard{} {} of {} (given: {})",
            if n_missing > 1 { "s" } else { "" },
            missing.join(", "),
            fingerprint.shards,
            given.join(", ")
        );
    }
    let mut parts: Vec<Option<Part>> = parts.into_iter().map(|(_, p)| Some(p)).collect();
    let ordered: Vec<Part> = order.iter().filter_map(|&(_, k)| parts[k].take()).collect();
    Ok((fingerprint, ordered))
}

/// The joined results of an `experiment` or `paper` run from its parts ([`join_parts`]):
/// every experiment over all seeds.
pub fn join(fingerprint: Fingerprint, ordered: Vec<Part>) -> anyhow::Result<Joined> {
    let results = rebuild(&fingerprint, ordered)?;
    Ok(Joined {
        fingerprint,
        results,
    })
}

/// Every experiment's per-strategy histories over all seeds, from complete parts in shard
/// order.
pub fn histories(f: &Fingerprint, parts: Vec<Part>) -> Vec<Vec<Vec<History>>> {
    // The histories the parts hold (the seeds, for complete parts), not the fingerprint's count.
    let held: usize = parts
        .iter()
        .map(|p| p.seed_range[1].saturating_sub(p.seed_range[0]))
        .fold(0, usize::saturating_add);
    let mut per_experiment: Vec<Vec<Vec<History>>> = f
        .experiments
        .iter()
        .map(|p| vec![Vec::with_capacity(held); p.strategies.len()])
        .collect();
    for part in parts {
        for (e, pe) in per_experiment.iter_mut().zip(part.experiments) {
            for (runs, pr) in e.iter_mut().zip(pe.runs) {
                runs.extend(pr.histories.into_iter().map(PartHistory::into_history));
            }
        }
    }
    per_experiment
}

/// The first field in which two fingerprints differ, for the error message.
fn difference(a: &Fingerprint, b: &Fingerprint) -> String {
    if a.command != b.command {
        format!("command {} vs {}", a.command, b.command)
    } else if a.ilirl_version != b.ilirl_version {
        format!("ilirl {} vs {}", a.ilirl_version, b.ilirl_version)
    } else if a.seed != b.seed {
        format!("--seed {} vs {}", a.seed, b.seed)
    } else if a.seeds != b.seeds {
        format!("--seeds {} vs {}", a.seeds, b.seeds)
    } else if a.shards != b.shards {
        format!("{} vs {} shards", a.shards, b.shards)
    } else if a.keep_weights != b.keep_weights {
        "one was run with --out, the other without".to_string()
    } else {
        "different experiment settings".to_string()
    }
}

/// The experiments' results over all seeds from complete parts in shard order. Every history
/// is checked against its experiment's task first (the recording indexes the demonstrations
/// and the features by them): an error names the part.
fn rebuild(f: &Fingerprint, parts: Vec<Part>) -> anyhow::Result<Vec<ExperimentResult>> {
    let mut built = Vec::with_capacity(f.experiments.len());
    for (k, p) in f.experiments.iter().enumerate() {
        let experiment = p.to_params(f)?.check()?;
        let task = experiment.build_task()?;
        for part in &parts {
            part.check_against(k, &task)?;
        }
        built.push((experiment, task));
    }
    let per_experiment = histories(f, parts);
    Ok(built
        .into_iter()
        .zip(per_experiment)
        .map(|((experiment, task), histories)| {
            let runs = experiment
                .strategies
                .iter()
                .zip(histories)
                .map(
                    |(&strategy, histories): (&Strategy, Vec<History>)| StrategyRuns {
                        strategy,
                        histories,
                    },
                )
                .collect();
            ExperimentResult {
                experiment,
                task,
                runs,
            }
        })
        .collect())
}

/// Restrict a validated experiment to `shard`'s seeds.
pub fn restrict(mut experiment: Experiment, shard: Option<Shard>) -> Experiment {
    if let Some(s) = shard {
        experiment.seed_range = s.seed_range(experiment.seeds);
    }
    experiment
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_seed_once_in_near_equal_blocks() {
        for seeds in [0, 1, 7, 12, 200, 201] {
            for count in 1..=9 {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.seed_range(seeds);
                    assert_eq!(r.start, next);
                    assert!(r.len() == seeds / count || r.len() == seeds / count + 1);
                    next = r.end;
                }
                assert_eq!(next, seeds);
            }
        }
        assert_eq!(
            Shard { index: 3, count: 8 }.describe(200),
            "shard 3/8: seeds 75..99"
        );
    }

    #[test]
    fn shard_syntax_is_checked() {
        assert_eq!(Shard::parse("0/1"), Ok(Shard { index: 0, count: 1 }));
        assert_eq!(Shard::parse("3/8"), Ok(Shard { index: 3, count: 8 }));
        for bad in ["8/8", "1/0", "3", "-1/4", "a/b", "1/2/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
