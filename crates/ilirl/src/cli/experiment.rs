//! `ilirl experiment`: one environment, several strategies, many seeds.

use std::path::PathBuf;

use clap::Args;

use super::{parse_learner_start, progress, with_threads};
use crate::experiment::recording;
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
    /// grid1, grid2, grid3 or hanoi.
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
    /// Estimate the learner's feature expectation from this many rollouts (exact if absent).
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
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write a Rerun recording here (.rrd): maps, curricula, curves per strategy and seed.
    #[arg(long)]
    out: Option<PathBuf>,
}

impl ExperimentArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let experiment = ExperimentParams {
            env: self.env,
            strategies: self.strategies,
            seeds: self.seeds,
            seed: self.seed,
            suboptimal: self.suboptimal,
            slip: self.slip,
            mc_rollouts: self.mc_rollouts,
            tol: self.tol,
            learner_start: self.learner_start,
            keep_weights: self.out.is_some(),
        }
        .check()?;
        let started = std::time::Instant::now();
        let bar = progress::bar(experiment.n_runs(), experiment.env.name());
        let result = with_threads(self.threads, || run(&experiment, &|| bar.inc(1)))??;
        bar.finish_and_clear();
        let summary = summarise(&result);
        out!("{}", render(&summary))?;
        eprintln!(
            "{} training runs in {:.2} s",
            experiment.n_runs(),
            started.elapsed().as_secs_f64()
        );
        let doc = Summary {
            ilirl_version: env!("CARGO_PKG_VERSION"),
            seed: experiment.seed,
            seeds: experiment.seeds,
            experiments: vec![summary],
        };
        if let Some(path) = &self.out {
            let (_, label) = recording::prefix_and_label(&experiment);
            let layout = [recording::layout_entry(
                &experiment,
                String::new(),
                label.clone(),
            )];
            let id = format!(
                "ilirl-experiment-{}-seed{}-{}",
                experiment.env.name(),
                experiment.seed,
                experiment.seeds
            );
            let recorder = Recorder::create(
                path,
                &id,
                &format!("ilirl experiment: {label}"),
                blueprint(&layout),
            )?;
            recorder.log_properties("experiment", experiment.seed, &format!("{experiment:?}"))?;
            recording::record_experiment(&recorder, "", &label, &result, &doc.experiments[0])?;
            recorder.log_tables(&render(&doc.experiments[0]))?;
            recorder.finish()?;
            eprintln!(
                "recording written to {} (open it with: rerun {})",
                path.display(),
                path.display()
            );
        }
        if let Some(path) = &self.summary {
            atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
            eprintln!("summary written to {}", path.display());
        }
        Ok(())
    }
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
