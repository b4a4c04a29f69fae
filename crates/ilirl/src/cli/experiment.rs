//! `ilirl experiment`: one environment, several strategies, many seeds.

use std::path::{Path, PathBuf};

use clap::Args;

use super::paper::write_part;
use super::{Pool, parse_learner_start, progress};
use crate::experiment::rerun_log;
use crate::experiment::run::ExperimentResult;
use crate::experiment::shard::{self, Fingerprint, Part, Shard};
use crate::experiment::summary::{ExperimentSummary, Summary, summarise};
use crate::experiment::{ExperimentParams, run};
use ilirl_core::teach::LearnerStart;
use ilirl_io::atomic;
use ilirl_record::Recorder;
use ilirl_record::log::blueprint;

/// Train online MaxEnt learners with several strategies from the same initialisations and
/// print the final errors with a paired test against each strategy's baseline.
///
/// Example: ilirl experiment --env grid1 --strategies random,r-cirl,p-cirl,spirl-0.01,batch --seeds 200 --summary out/grid1.json
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// grid1, grid2, grid3, hanoi, or an MDP JSON file (a path ending in .json, the format of
    /// `ilirl mdp export`; it must have true_weights; its demonstrations are used when it has
    /// them, else they are sampled from the hard-optimal policy of true_weights, one from each
    /// state of positive start probability).
    #[arg(long, default_value = "grid1")]
    env: String,
    /// Comma-separated: random, r-cirl, p-cirl, anti-r, anti-p, omniscient, batch, spirl-<lambda step>.
    #[arg(long, value_delimiter = ',', default_value = "random")]
    strategies: Vec<String>,
    /// Number of learner initialisations w0 ~ U[-1,1]^d.
    #[arg(long, default_value_t = 200)]
    seeds: usize,
    /// Run seed: decides w0, the random teacher's orders, sampled demonstrations and rollouts.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Fraction of random actions in the demonstrations (suboptimal expert), in [0, 1].
    #[arg(long, default_value_t = 0.0)]
    suboptimal: f64,
    /// Probability that a move is random, for teacher and learner, in [0, 1].
    #[arg(long, default_value_t = 0.0)]
    slip: f64,
    /// Estimate the learner's feature expectation from this many rollouts, 1 to 10^6 (exact if
    /// absent).
    #[arg(long)]
    mc_rollouts: Option<usize>,
    /// Where the learner's own feature expectation starts: minibatch (its demonstrations'
    /// start states) or global (all demonstrations' starts, P0).
    #[arg(long, default_value = "minibatch", value_parser = parse_learner_start)]
    learner_start: LearnerStart,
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
    /// Write a Rerun recording here (.rrd): maps, curricula, curves per strategy and seed.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard K of N of the seeds (see `ilirl paper --help`); --summary then writes
    /// a part for `ilirl merge`, and no table is printed.
    #[arg(long, value_parser = Shard::parse)]
    shard: Option<Shard>,
}

impl ExperimentArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let keep_weights = self.out.is_some();
        let params = ExperimentParams {
            env: self.env,
            strategies: self.strategies,
            seeds: self.seeds,
            seed: self.seed,
            suboptimal: self.suboptimal,
            slip: self.slip,
            mc_rollouts: self.mc_rollouts,
            tol: self.tol,
            learner_start: self.learner_start,
            keep_weights,
            choices: String::new(),
        };
        let whole = params.clone().check()?;
        let pool = Pool::new(self.threads)?;
        super::check_outputs(&[self.out.as_deref(), self.summary.as_deref()])?;
        let properties = format!("{whole:?}");
        let experiment = shard::restrict(whole, self.shard);
        if let Some(s) = self.shard {
            eprintln!("{}", s.describe(experiment.seeds));
        }
        let started = std::time::Instant::now();
        let bar = progress::bar(experiment.n_runs(), experiment.env.name());
        let result = pool.install(|| run(&experiment, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        eprintln!(
            "{} training runs in {:.2} s",
            experiment.n_runs(),
            started.elapsed().as_secs_f64()
        );
        match self.shard {
            None => report(
                &properties,
                &result,
                self.out.as_deref(),
                self.summary.as_deref(),
            ),
            Some(s) => {
                if let Some(path) = &self.out {
                    record(&properties, &result, &summarise(&result), path, Some(s))?;
                }
                if let Some(path) = &self.summary {
                    let mut f = Fingerprint::new(
                        "experiment",
                        experiment.seed,
                        experiment.seeds,
                        s.count,
                        keep_weights,
                        std::slice::from_ref(&params),
                    );
                    f.properties = properties;
                    write_part(path, &Part::new(f, s, std::slice::from_ref(&result)))?;
                }
                Ok(())
            }
        }
    }
}

/// Print, record and summarise a whole experiment (`ilirl experiment` and `ilirl merge`);
/// `properties` are the settings as logged into the recording.
pub(crate) fn report(
    properties: &str,
    result: &ExperimentResult,
    out: Option<&Path>,
    summary_path: Option<&Path>,
) -> anyhow::Result<()> {
    let experiment = &result.experiment;
    let summary = summarise(result);
    out!("{}", render(&summary))?;
    let doc = Summary {
        ilirl_version: env!("CARGO_PKG_VERSION"),
        seed: experiment.seed,
        seeds: experiment.seeds,
        experiments: vec![summary],
    };
    if let Some(path) = out {
        record(properties, result, &doc.experiments[0], path, None)?;
    }
    if let Some(path) = summary_path {
        atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
        eprintln!("summary written to {}", path.display());
    }
    Ok(())
}

/// The recording of one experiment at `path` (a shard's has its own recording id).
fn record(
    properties: &str,
    result: &ExperimentResult,
    summary: &ExperimentSummary,
    path: &Path,
    shard: Option<Shard>,
) -> anyhow::Result<()> {
    let experiment = &result.experiment;
    let (_, label) = rerun_log::prefix_and_label(experiment);
    let layout = [rerun_log::layout_entry(
        experiment,
        String::new(),
        label.clone(),
    )];
    let mut id = format!(
        "ilirl-experiment-{}-seed{}-{}",
        experiment.env.name(),
        experiment.seed,
        experiment.seeds
    );
    if let Some(s) = shard {
        id.push_str(&format!("-shard{}of{}", s.index, s.count));
    }
    let recorder = Recorder::create(
        path,
        &id,
        &format!("ilirl experiment: {label}"),
        blueprint(&layout),
    )?;
    recorder.log_properties("experiment", experiment.seed, properties)?;
    rerun_log::record_experiment(&recorder, "", &label, result, summary)?;
    recorder.log_tables(&render(summary))?;
    recorder.finish()?;
    eprintln!(
        "recording written to {} (open it with: rerun {})",
        path.display(),
        path.display()
    );
    Ok(())
}

/// A Markdown table of one experiment's final errors.
pub fn render(s: &ExperimentSummary) -> String {
    let mut out = format!(
        "## {} ({} demonstrations, horizon {}, suboptimal {}, slip {}, learner start {}{})\n\n",
        s.env,
        s.n_demos,
        s.horizon,
        s.suboptimal,
        s.slip,
        s.learner_start,
        s.mc_rollouts
            .map(|n| format!(", {n} Monte-Carlo rollouts"))
            .unwrap_or_default()
    );
    out.push_str(
        "| strategy | steps | feature error | reward error | vs baseline (feature error) |\n",
    );
    out.push_str("|---|---|---|---|---|\n");
    for x in &s.strategies {
        let test = match (&x.baseline, x.feature_test) {
            (Some(b), Some(t)) => {
                format!(
                    "{b}: {:+.4} [{:+.4}, {:+.4}], {}",
                    t.mean_diff,
                    t.ci95_low,
                    t.ci95_high,
                    ilirl_core::stats::format_p(t.p_value, 2)
                )
            }
            _ => "-".into(),
        };
        out.push_str(&format!(
            "| {} | {:.1} | {:.4} ± {:.4} | {:.4} ± {:.4} | {} |\n",
            x.strategy,
            x.steps_mean,
            x.final_feature_error_mean,
            x.final_feature_error_std,
            x.final_reward_error_mean,
            x.final_reward_error_std,
            test
        ));
    }
    out.push('\n');
    out
}
