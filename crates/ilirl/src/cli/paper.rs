//! `ilirl paper`: every table of the paper.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::{parse_learner_start, progress, with_threads};
use crate::experiment::paper::{PaperParams, render_tables};
use crate::experiment::summary::{Summary, summarise};
use crate::experiment::{Experiment, ExperimentParams, recording, run};
use ilirl_core::teach::LearnerStart;
use ilirl_io::atomic;
use ilirl_record::Recorder;
use ilirl_record::log::blueprint;

/// Run the paper's Tables 1-6 and its Monte-Carlo figures, and print them as Markdown: mean ±
/// std over seeds and a paired t-test against the table's baseline (random teacher for CIRL,
/// batch learner for SPIRL).
///
/// Example: ilirl paper --seeds 200 --summary out/paper.json
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Learner initialisations per environment and strategy.
    #[arg(long, default_value_t = 200)]
    seeds: usize,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Rollouts per learner feature expectation in the Monte-Carlo experiment.
    #[arg(long, default_value_t = 20)]
    mc_rollouts: usize,
    /// Random transitions in the Monte-Carlo experiment.
    #[arg(long, default_value_t = 0.2)]
    mc_slip: f64,
    /// minibatch or global: see `ilirl experiment --help`.
    #[arg(long, default_value = "minibatch", value_parser = parse_learner_start)]
    learner_start: LearnerStart,
    /// Only these environments (comma-separated; default all).
    #[arg(long, value_delimiter = ',')]
    envs: Vec<String>,
    /// Soft value iteration tolerance: a bound on the value error (it stops once
    /// ||B(V) - V||_inf <= tol * (1 - gamma); the default stops at a residual of 1e-8).
    #[arg(long, default_value_t = crate::experiment::run::DEFAULT_TOL)]
    tol: f64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write a Rerun recording of every experiment here (.rrd), one tab per experiment.
    #[arg(long)]
    out: Option<PathBuf>,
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
            envs: Vec::new(),
            tol: p.tol,
            threads: None,
            summary: None,
            out: None,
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
        let params = PaperParams {
            seeds: self.seeds,
            seed: self.seed,
            mc_rollouts: self.mc_rollouts,
            mc_slip: self.mc_slip,
            learner_start: self.learner_start,
            envs: self.envs,
            tol: self.tol,
        };
        let experiments: Vec<Experiment> = params
            .experiments()
            .into_iter()
            .map(|e| {
                ExperimentParams {
                    keep_weights: self.out.is_some(),
                    ..e
                }
                .check()
            })
            .collect::<anyhow::Result<_>>()
            .context("paper settings")?;
        if experiments.is_empty() {
            anyhow::bail!("--envs selects no experiment; use grid1, grid2, grid3, hanoi");
        }
        let total: usize = experiments.iter().map(Experiment::n_runs).sum();
        let started = std::time::Instant::now();
        let bar = progress::bar(total, "paper");
        let recorder = match &self.out {
            Some(path) => {
                let layout: Vec<_> = experiments
                    .iter()
                    .map(|e| {
                        let (prefix, label) = recording::prefix_and_label(e);
                        recording::layout_entry(e, prefix, label)
                    })
                    .collect();
                let id = format!(
                    "ilirl-paper-seed{}-{}-{:?}",
                    params.seed, params.seeds, params.learner_start
                );
                let r =
                    Recorder::create(path, &id, "ilirl paper: every table", blueprint(&layout))?;
                r.log_properties("paper", params.seed, &format!("{params:?}"))?;
                Some(r)
            }
            None => None,
        };
        let mut summaries = Vec::new();
        let mut timings = Vec::new();
        for e in &experiments {
            let t = std::time::Instant::now();
            let result = with_threads(self.threads, || run(e, &|| bar.inc(1)))??;
            let summary = summarise(&result);
            if let Some(r) = &recorder {
                let (prefix, label) = recording::prefix_and_label(e);
                recording::record_experiment(r, &prefix, &label, &result, &summary)?;
            }
            summaries.push(summary);
            timings.push((e.env.name(), e.variant.label(), t.elapsed().as_secs_f64()));
        }
        bar.finish_and_clear();
        let tables = render_tables(&summaries);
        out!("{tables}")?;
        if let (Some(r), Some(path)) = (recorder, &self.out) {
            r.log_tables(&tables)?;
            r.finish()?;
            eprintln!(
                "recording written to {} (open it with: rerun {})",
                path.display(),
                path.display()
            );
        }
        for (env, variant, secs) in &timings {
            eprintln!("  {env:6} {variant:40} {secs:7.2} s");
        }
        eprintln!(
            "{total} training runs ({} seeds) in {:.2} s on {} threads",
            params.seeds,
            started.elapsed().as_secs_f64(),
            self.threads.unwrap_or_else(rayon::current_num_threads)
        );
        if let Some(path) = &self.summary {
            let doc = Summary {
                ilirl_version: env!("CARGO_PKG_VERSION"),
                seed: params.seed,
                seeds: params.seeds,
                experiments: summaries,
            };
            atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
            eprintln!("summary written to {}", path.display());
        }
        Ok(())
    }
}
