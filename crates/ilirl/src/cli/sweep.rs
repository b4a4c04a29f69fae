//! `ilirl sweep`: run an experiment spec's cells and test the paper's claims in each.

use std::path::PathBuf;

use clap::Args;

use super::{Pool, progress};
use crate::experiment::spec;
use crate::experiment::sweep::{atlas, experiments, render_atlas, run_sweep};
use crate::experiment::sweep_rerun;
use ilirl_io::atomic;

/// Run every cell of an experiment spec (a TOML file: seeds, seed, strategies, single choices
/// at the top and `[axes]` with a list of values per choice; see the README) from the same
/// learner seeds, test the paper's claims in each cell (paired t-tests, Holm-corrected over
/// the sweep) and print the claims atlas as Markdown. Spec errors (unknown keys, bad values,
/// empty axes) and an unwritable `--out` name the file, before any work.
///
/// Example: ilirl sweep specs/paper-open-choices.toml --summary atlas.json --out atlas.rrd
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The experiment spec (.toml).
    spec: PathBuf,
    /// Write the atlas JSON here.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Write a Rerun recording here (.rrd): a heatmap per claim, every cell's mean curves,
    /// the atlas tables.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

impl SweepArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let spec = spec::read_sweep(&self.spec)?;
        let pool = Pool::new(self.threads)?;
        let experiments = experiments(&spec)?;
        super::check_outputs(&[self.out.as_deref(), self.summary.as_deref()])?;
        let total: usize = experiments.iter().map(|e| e.n_runs()).sum();
        eprintln!(
            "{}: {} cells x {} strategies x {} seeds = {total} training runs",
            self.spec.display(),
            spec.cells.len(),
            spec.strategies.len(),
            spec.seeds
        );
        let started = std::time::Instant::now();
        let bar = progress::bar(total, "sweep");
        let cells = pool.install(|| run_sweep(&spec, &experiments, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        let secs = started.elapsed().as_secs_f64();
        let tables = render_atlas(&spec, &cells);
        out!("{tables}")?;
        eprintln!(
            "sweep: {total} training runs in {secs:.1} s on {} threads ({:.0} runs/s)",
            pool.threads(),
            total as f64 / secs.max(1e-9)
        );
        if let Some(path) = &self.summary {
            let doc = atlas(&spec, &cells);
            atomic::write_bytes(path, &serde_json::to_vec_pretty(&doc)?)?;
            eprintln!("atlas written to {}", path.display());
        }
        if let Some(path) = &self.out {
            sweep_rerun::record_sweep(path, &self.spec, &spec, &cells, tables)?;
            eprintln!(
                "recording written to {} (open it with: rerun {})",
                path.display(),
                path.display()
            );
        }
        Ok(())
    }
}
