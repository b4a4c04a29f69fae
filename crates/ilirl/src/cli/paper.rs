//! `ilirl paper`: every table of the paper.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use super::{Pool, parse_learner_start, progress};
use crate::experiment::paper::{PaperParams, render_tables};
use crate::experiment::run::{ExperimentResult, MEMORY_LIMIT_BYTES};
use crate::experiment::shard::{self, Fingerprint, Part, Shard};
use crate::experiment::summary::{ExperimentSummary, Summary, summarise};
use crate::experiment::{Experiment, ExperimentParams, rerun_log, run};
use ilirl_core::teach::LearnerStart;
use ilirl_core::teach::train::MAX_MC_ROLLOUTS;
use ilirl_io::atomic;
use ilirl_record::Recorder;
use ilirl_record::log::blueprint;

/// Run the paper's Tables 1-6 and its Monte-Carlo figures, and print them as Markdown: mean ±
/// std over seeds, a paired t-test against the table's baseline (random teacher for CIRL,
/// batch learner for SPIRL) and the distance to the paper's published values. The defaults
/// (the global reading, feature expectations discounted by 1 - gamma, SGD 1/t, the
/// hard-optimal expert) reproduce the most of the paper's orderings in the sweep
/// specs/paper-open-choices.toml; --spec runs the tables under any other single choices.
///
/// Example: ilirl paper --seeds 200 --summary out/paper.json
///
/// Example: ilirl paper --spec specs/paper-best-fit.toml
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Learner initialisations per environment and strategy.
    #[arg(long, default_value_t = 200)]
    seeds: usize,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Rollouts per learner feature expectation in the Monte-Carlo experiment, 1 to 10^6.
    #[arg(long, default_value_t = 20)]
    mc_rollouts: usize,
    /// Random transitions in the Monte-Carlo experiment, a probability in [0, 1].
    #[arg(long, default_value_t = 0.2)]
    mc_slip: f64,
    /// minibatch or global: see `ilirl experiment --help`. The default, global, and
    /// --normalise discount are chosen by the sweep specs/paper-open-choices.toml (README).
    #[arg(long, default_value = "global", value_parser = parse_learner_start)]
    learner_start: LearnerStart,
    /// none or discount: feature expectations times (1 - gamma) in the gradient and the
    /// errors (discount, the default: the paper's tables' scale) or raw (none).
    #[arg(long, default_value = crate::experiment::paper::DEFAULT_NORMALISE, value_parser = ["none", "discount"])]
    normalise: String,
    /// Only these environments (comma-separated, of grid1, grid2, grid3, hanoi; default all).
    #[arg(long, value_delimiter = ',')]
    envs: Vec<String>,
    /// Soft value iteration tolerance: a bound on the value error (it stops once
    /// ||B(V) - V||_inf <= tol * (1 - gamma); the default stops at a residual of 1e-8).
    #[arg(long, default_value_t = crate::experiment::run::DEFAULT_TOL)]
    tol: f64,
    /// Worker threads, 1 to 1024 (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write a Rerun recording of every experiment here (.rrd), one tab per experiment.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Take the choices the paper leaves open from an experiment spec (a TOML file with single
    /// values and no axes, e.g. specs/paper-best-fit.toml): normalise, error_scale, expert,
    /// optimizer, features (gridworlds only), w_star_scale, w0_range, horizon, demos, and
    /// learner_start (over the flag). The run stays the command line's (--seeds, --seed; the
    /// tables' strategies); env, suboptimal, slip and mc_rollouts are the tables' own.
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Run only shard K of N of the seeds (0 <= K < N; shard K runs seed indices
    /// floor(K S / N) .. floor((K+1) S / N) - 1 of S); --summary then writes a part for
    /// `ilirl merge` instead of the summary, and no tables are printed.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
}

impl Default for PaperArgs {
    fn default() -> Self {
        let p = PaperParams::default();
        PaperArgs {
            seeds: p.seeds,
            seed: p.seed,
            mc_rollouts: p.mc_rollouts,
            mc_slip: p.mc_slip,
            learner_start: p.learner_start,
            normalise: crate::experiment::paper::DEFAULT_NORMALISE.to_string(),
            envs: Vec::new(),
            tol: p.tol,
            threads: None,
            summary: None,
            out: None,
            spec: None,
            shard: None,
        }
    }
}

impl PaperArgs {
    /// The main job (`ilirl` with no arguments): the defaults, recorded to recordings/paper.rrd.
    pub fn main_job() -> Self {
        PaperArgs {
            out: Some(PathBuf::from("recordings/paper.rrd")),
            ..PaperArgs::default()
        }
    }

    pub fn run(self) -> anyhow::Result<()> {
        self.check()?;
        let flags = vec![(
            "normalise".to_string(),
            toml::Value::from(self.normalise.clone()),
        )];
        let (learner_start, choices) = match &self.spec {
            Some(path) => spec_choices(path, self.learner_start, flags)?,
            None => (self.learner_start, flags),
        };
        let params = PaperParams {
            seeds: self.seeds,
            seed: self.seed,
            mc_rollouts: self.mc_rollouts,
            mc_slip: self.mc_slip,
            learner_start,
            envs: self.envs,
            tol: self.tol,
            choices,
        };
        let keep_weights = self.out.is_some();
        let unchecked: Vec<ExperimentParams> = params
            .experiments()
            .into_iter()
            .map(|e| ExperimentParams { keep_weights, ..e })
            .collect();
        let experiments: Vec<Experiment> = unchecked
            .iter()
            .map(|e| e.clone().check().map(|e| shard::restrict(e, self.shard)))
            .collect::<anyhow::Result<_>>()
            .context("paper settings")?;
        if experiments.is_empty() {
            anyhow::bail!("--envs selects no experiment; use grid1, grid2, grid3, hanoi");
        }
        // A sharded run keeps every experiment's results until its part is written.
        if self.shard.is_some() {
            let bytes = experiments
                .iter()
                .fold(0u64, |sum, e| sum.saturating_add(e.results_bytes()));
            if bytes > MEMORY_LIMIT_BYTES {
                anyhow::bail!(
                    "--seeds {} in one shard of every experiment needs ~{:.1} GiB of results, more than the {} GiB limit; use fewer seeds or more shards",
                    self.seeds,
                    bytes as f64 / (1u64 << 30) as f64,
                    MEMORY_LIMIT_BYTES >> 30
                );
            }
        }
        let pool = Pool::new(self.threads)?;
        super::check_outputs(&[self.out.as_deref(), self.summary.as_deref()])?;
        let report = PaperReport {
            properties: format!("{params:?}"),
            seed: params.seed,
            seeds: params.seeds,
            learner_start: params.learner_start,
        };
        let fingerprint = self.shard.map(|s| {
            let mut f = Fingerprint::new(
                "paper",
                params.seed,
                params.seeds,
                s.count,
                keep_weights,
                &unchecked,
            );
            f.properties = report.properties.clone();
            f
        });
        if let Some(s) = self.shard {
            eprintln!("{}", s.describe(params.seeds));
        }
        let total: usize = experiments.iter().map(Experiment::n_runs).sum();
        let started = std::time::Instant::now();
        let bar = progress::bar(total, "paper");
        let recorder = match &self.out {
            Some(path) => Some(report.recorder(path, &experiments, self.shard)?),
            None => None,
        };
        let mut summaries = Vec::new();
        let mut results = Vec::new();
        let mut timings = Vec::new();
        for e in &experiments {
            let t = std::time::Instant::now();
            let result = pool.install(|| run(e, &|| bar.inc(1)))?;
            summaries.push(report.record(recorder.as_ref(), &result)?);
            if fingerprint.is_some() {
                results.push(result);
            }
            timings.push((e.env.name(), e.variant.label(), t.elapsed().as_secs_f64()));
        }
        bar.finish_and_clear();
        let tables = render_tables(&summaries);
        if self.shard.is_none() {
            out!("{tables}")?;
        }
        report.finish(recorder, self.out.as_deref(), &tables)?;
        for (env, variant, secs) in &timings {
            eprintln!("  {env:6} {variant:40} {secs:7.2} s");
        }
        eprintln!(
            "{total} training runs ({} seeds) in {:.2} s on {} threads",
            experiments.first().map_or(0, |e| e.seed_range.len()),
            started.elapsed().as_secs_f64(),
            pool.threads()
        );
        match (&self.summary, fingerprint, self.shard) {
            (Some(path), Some(f), Some(s)) => write_part(path, &Part::new(f, s, &results)),
            (Some(path), _, _) => report.write_summary(path, summaries),
            (None, _, _) => Ok(()),
        }
    }
}

impl PaperArgs {
    /// The flags the experiments' own checks do not see (or would name differently): every
    /// one is checked, whichever environments `--envs` selects.
    fn check(&self) -> anyhow::Result<()> {
        const ENVS: [&str; 4] = ["grid1", "grid2", "grid3", "hanoi"];
        if let Some(e) = self.envs.iter().find(|e| !ENVS.contains(&e.as_str())) {
            anyhow::bail!("--envs: unknown environment {e:?}; use grid1, grid2, grid3, hanoi");
        }
        if !(1..=MAX_MC_ROLLOUTS).contains(&self.mc_rollouts) {
            anyhow::bail!(
                "--mc-rollouts must be between 1 and {MAX_MC_ROLLOUTS} (10^6), got {}",
                self.mc_rollouts
            );
        }
        if !(0.0..=1.0).contains(&self.mc_slip) {
            anyhow::bail!(
                "--mc-slip must be a probability in [0, 1], got {}",
                self.mc_slip
            );
        }
        super::check_threads(self.threads)?;
        Ok(())
    }
}

/// The choices of the spec at `path` for the paper's tables over the flags' `choices`, and the
/// learner start (the spec's if it sets one, else `flag`).
fn spec_choices(
    path: &Path,
    flag: LearnerStart,
    mut choices: Vec<(String, toml::Value)>,
) -> anyhow::Result<(LearnerStart, Vec<(String, toml::Value)>)> {
    let spec = crate::experiment::spec::read(path)?;
    let Some(cell) = spec.single_cell() else {
        let names: Vec<&str> = spec.axes.iter().map(|(a, _)| a.as_str()).collect();
        anyhow::bail!(
            "{}: --spec takes single choices, but the spec sweeps {names:?} ({} cells); \
             run it with `ilirl sweep`, or set one value per choice",
            path.display(),
            spec.cells.len()
        );
    };
    let spec_start = cell.learner_start;
    let mut learner_start = flag;
    for (axis, value) in spec.set {
        match axis.as_str() {
            "env" | "suboptimal" | "slip" | "mc_rollouts" => anyhow::bail!(
                "{}: {axis} is set by the paper's tables themselves (every environment, \
                 Tables 5-6's random actions, the Monte-Carlo figures); remove it",
                path.display()
            ),
            "learner_start" => learner_start = spec_start,
            _ => {
                choices.retain(|(a, _)| *a != axis);
                choices.push((axis, value));
            }
        }
    }
    Ok((learner_start, choices))
}

/// What the paper run's outputs (tables, recording, summary) need besides the results: shared
/// by `ilirl paper` and `ilirl merge`, so that a merged sweep writes the same bytes.
pub(crate) struct PaperReport {
    /// The settings as logged into the recording.
    pub properties: String,
    pub seed: u64,
    pub seeds: usize,
    pub learner_start: LearnerStart,
}

impl PaperReport {
    /// A recording at `path` laid out for `experiments`.
    pub fn recorder(
        &self,
        path: &Path,
        experiments: &[Experiment],
        shard: Option<Shard>,
    ) -> anyhow::Result<Recorder> {
        let layout: Vec<_> = experiments
            .iter()
            .map(|e| {
                let (prefix, label) = rerun_log::prefix_and_label(e);
                rerun_log::layout_entry(e, prefix, label)
            })
            .collect();
        let mut id = format!(
            "ilirl-paper-seed{}-{}-{:?}",
            self.seed, self.seeds, self.learner_start
        );
        if let Some(s) = shard {
            id.push_str(&format!("-shard{}of{}", s.index, s.count));
        }
        let r = Recorder::create(path, &id, "ilirl paper: every table", blueprint(&layout))?;
        r.log_properties("paper", self.seed, &self.properties)?;
        Ok(r)
    }

    /// Summarise one experiment and log it to the recording, if any.
    pub fn record(
        &self,
        recorder: Option<&Recorder>,
        result: &ExperimentResult,
    ) -> anyhow::Result<ExperimentSummary> {
        let summary = summarise(result);
        if let Some(r) = recorder {
            let (prefix, label) = rerun_log::prefix_and_label(&result.experiment);
            rerun_log::record_experiment(r, &prefix, &label, result, &summary)?;
        }
        Ok(summary)
    }

    /// Log the tables and close the recording.
    pub fn finish(
        &self,
        recorder: Option<Recorder>,
        path: Option<&Path>,
        tables: &str,
    ) -> anyhow::Result<()> {
        if let (Some(r), Some(path)) = (recorder, path) {
            r.log_tables(tables)?;
            r.finish()?;
            eprintln!(
                "recording written to {} (open it with: rerun {})",
                path.display(),
                path.display()
            );
        }
        Ok(())
    }

    /// The summary JSON of the whole sweep.
    pub fn write_summary(
        &self,
        path: &Path,
        summaries: Vec<ExperimentSummary>,
    ) -> anyhow::Result<()> {
        let doc = Summary {
            ilirl_version: env!("CARGO_PKG_VERSION"),
            seed: self.seed,
            seeds: self.seeds,
            experiments: summaries,
        };
        atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
        eprintln!("summary written to {}", path.display());
        Ok(())
    }
}

/// Write a shard's part (atomically).
pub(crate) fn write_part(path: &Path, part: &Part) -> anyhow::Result<()> {
    atomic::write_bytes(path, &serde_json::to_vec(part)?)?;
    eprintln!(
        "part {}/{} written to {} (join the parts with: ilirl merge PART.json ...)",
        part.shard,
        part.fingerprint.shards,
        path.display()
    );
    Ok(())
}
