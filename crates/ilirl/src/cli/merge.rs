//! `ilirl merge`: join the parts of a sharded sweep into the unsharded run's outputs.

use std::path::PathBuf;

use clap::Args;

use super::experiment;
use super::paper::PaperReport;
use crate::experiment::paper::render_tables;
use crate::experiment::shard;

/// Join the parts written by `--shard K/N --summary PART.json` runs of `ilirl paper` or
/// `ilirl experiment` (in any order) and write what the unsharded run writes: the tables on
/// stdout, the summary JSON (byte-identical to the unsharded run's) and the recording. Parts
/// of different runs, a missing or a repeated shard are errors naming the files and the
/// missing shard numbers; nothing is written then.
///
/// Example: ilirl merge parts/paper-*.json --summary paper.json --out paper.rrd
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files, one per shard.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Write the merged summary JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write the merged Rerun recording here (.rrd); the parts must come from runs with --out.
    #[arg(long)]
    out: Option<PathBuf>,
}

impl MergeArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let started = std::time::Instant::now();
        let (fingerprint, parts) = shard::join_parts(&self.parts)?;
        if fingerprint.command == "robot" {
            return self.robot(&fingerprint, parts);
        }
        let joined = shard::join(fingerprint, parts)?;
        let f = &joined.fingerprint;
        if self.out.is_some() && !f.keep_weights {
            anyhow::bail!(
                "--out needs parts written by runs with --out (these keep no learned weights); \
                 rerun the shards with --out, or merge without it"
            );
        }
        eprintln!(
            "joined {} parts of `ilirl {}` ({} seeds) in {:.2} s",
            f.shards,
            f.command,
            f.seeds,
            started.elapsed().as_secs_f64()
        );
        match f.command.as_str() {
            "experiment" => {
                let [result] = joined.results.as_slice() else {
                    anyhow::bail!(
                        "an experiment part holds {} experiments, not one",
                        joined.results.len()
                    );
                };
                experiment::report(
                    &f.properties,
                    result,
                    self.out.as_deref(),
                    self.summary.as_deref(),
                )
            }
            "paper" => {
                let report = PaperReport {
                    properties: f.properties.clone(),
                    seed: f.seed,
                    seeds: f.seeds,
                    learner_start: joined
                        .results
                        .first()
                        .map(|r| r.experiment.train.learner_start)
                        .unwrap_or_default(),
                };
                let experiments: Vec<_> = joined
                    .results
                    .iter()
                    .map(|r| r.experiment.clone())
                    .collect();
                let recorder = match &self.out {
                    Some(path) => Some(report.recorder(path, &experiments, None)?),
                    None => None,
                };
                let summaries = joined
                    .results
                    .iter()
                    .map(|r| report.record(recorder.as_ref(), r))
                    .collect::<anyhow::Result<Vec<_>>>()?;
                let tables = render_tables(&summaries);
                out!("{tables}")?;
                report.finish(recorder, self.out.as_deref(), &tables)?;
                match &self.summary {
                    Some(path) => report.write_summary(path, summaries),
                    None => Ok(()),
                }
            }
            other => anyhow::bail!("parts of `ilirl {other}` cannot be merged"),
        }
    }

    /// Join the parts of `ilirl robot --shard`: the summary and the experiment's table.
    fn robot(
        &self,
        fingerprint: &shard::Fingerprint,
        parts: Vec<shard::Part>,
    ) -> anyhow::Result<()> {
        if self.out.is_some() {
            anyhow::bail!(
                "--out: a robot sweep's recording is written by the unsharded `ilirl robot` \
                 (the shards write none); merge robot parts with --summary only"
            );
        }
        let (summary, bytes) = crate::robot_experiment::summary::join(fingerprint, parts)?;
        out!("{}", experiment::render(&summary))?;
        if let Some(path) = &self.summary {
            ilirl_io::atomic::write_bytes(path, &bytes)?;
            eprintln!("summary written to {}", path.display());
        }
        Ok(())
    }
}
