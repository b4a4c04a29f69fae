//! A sweep over the choices the paper leaves open: every cell of a spec (`spec`) run as one
//! experiment with the same learner seeds (the same w0 for every strategy and every cell of a
//! seed index, wherever the cells' feature dimension and w0 range agree), its summary, and the
//! paper's claims tested in it (`claims`), Holm-corrected over the whole sweep. Results are
//! gathered in cell and seed order: bit-identical at any thread count.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::Context;
use serde::Serialize;

use super::claims::{self, Claim};
use super::run::{Experiment, ExperimentParams, run};
use super::spec::{Cell, SweepSpec};
use super::summary::{ExperimentSummary, summarise};
use ilirl_core::env::build_task_with;

/// One cell's outcome.
#[derive(Debug, Clone)]
pub struct CellResult {
    pub cell: Cell,
    pub summary: ExperimentSummary,
    pub claims: Vec<Claim>,
}

/// The validated experiment of `cell`.
pub fn cell_experiment(spec: &SweepSpec, cell: &Cell) -> anyhow::Result<Experiment> {
    let mut e = ExperimentParams {
        env: cell.env.name().to_string(),
        strategies: spec.strategies.clone(),
        seeds: spec.seeds,
        seed: spec.seed,
        suboptimal: cell.suboptimal,
        slip: cell.slip,
        mc_rollouts: cell.mc_rollouts,
        learner_start: cell.learner_start,
        keep_weights: false,
        ..ExperimentParams::new(cell.env.name())
    }
    .check()?;
    cell.optimizer.check().context("optimizer")?;
    e.choices = cell.choices;
    e.w0_range = cell.w0_range;
    e.train.rate = cell.optimizer;
    e.train.normalise = cell.normalise;
    e.train.error_scale = cell.error_scale;
    Ok(e)
}

/// Every cell's experiment, validated (tasks built once and dropped) before any training.
pub fn experiments(spec: &SweepSpec) -> anyhow::Result<Vec<Experiment>> {
    spec.cells
        .iter()
        .map(|cell| {
            let e = cell_experiment(spec, cell)?;
            build_task_with(e.env, e.variant, &e.choices, e.soft_vi(), e.seed)?;
            Ok(e)
        })
        .collect::<anyhow::Result<_>>()
}

/// Run every cell (`tick` once per training run), then correct the claims over the sweep.
pub fn run_sweep(
    spec: &SweepSpec,
    experiments: &[Experiment],
    tick: &(dyn Fn() + Sync),
) -> anyhow::Result<Vec<CellResult>> {
    let mut cells = Vec::with_capacity(spec.cells.len());
    for (cell, e) in spec.cells.iter().zip(experiments) {
        let result = run(e, tick).with_context(|| format!("cell {}", cell.name()))?;
        let summary = summarise(&result);
        let claims = claims::cell_claims(&result, &summary);
        cells.push(CellResult {
            cell: cell.clone(),
            summary,
            claims,
        });
    }
    let mut all: Vec<Vec<Claim>> = cells
        .iter_mut()
        .map(|c| std::mem::take(&mut c.claims))
        .collect();
    claims::holm(&mut all);
    for (c, claims) in cells.iter_mut().zip(all) {
        c.claims = claims;
    }
    Ok(cells)
}

/// The atlas JSON.
#[derive(Debug, Serialize)]
pub struct Atlas<'a> {
    pub ilirl_version: &'static str,
    pub seed: u64,
    pub seeds: usize,
    pub strategies: &'a [String],
    /// The swept axes and their values, in the cells' order.
    pub axes: Vec<AxisValues<'a>>,
    /// Claims tested in the whole sweep (Holm's m).
    pub holm_tests: usize,
    pub cells: Vec<AtlasCell<'a>>,
}

#[derive(Debug, Serialize)]
pub struct AxisValues<'a> {
    pub axis: &'a str,
    pub values: &'a [String],
}

#[derive(Debug, Serialize)]
pub struct AtlasCell<'a> {
    pub axes: BTreeMap<&'a str, &'a str>,
    pub results: BTreeMap<String, StrategyResult>,
    pub claims: BTreeMap<&'a str, &'a Claim>,
}

/// A strategy's final errors in a cell (the summary's keys).
#[derive(Debug, Serialize)]
pub struct StrategyResult {
    pub final_feature_error_mean: f64,
    pub final_feature_error_std: f64,
    pub final_reward_error_mean: f64,
    pub final_reward_error_std: f64,
    pub steps_mean: f64,
}

pub fn atlas<'a>(spec: &'a SweepSpec, cells: &'a [CellResult]) -> Atlas<'a> {
    Atlas {
        ilirl_version: env!("CARGO_PKG_VERSION"),
        seed: spec.seed,
        seeds: spec.seeds,
        strategies: &spec.strategies,
        axes: spec
            .axes
            .iter()
            .map(|(a, v)| AxisValues { axis: a, values: v })
            .collect(),
        holm_tests: cells.iter().map(|c| c.claims.len()).sum(),
        cells: cells
            .iter()
            .map(|c| AtlasCell {
                axes: c
                    .cell
                    .labels
                    .iter()
                    .map(|(a, v)| (a.as_str(), v.as_str()))
                    .collect(),
                results: c
                    .summary
                    .strategies
                    .iter()
                    .map(|s| {
                        (
                            s.strategy.clone(),
                            StrategyResult {
                                final_feature_error_mean: s.final_feature_error_mean,
                                final_feature_error_std: s.final_feature_error_std,
                                final_reward_error_mean: s.final_reward_error_mean,
                                final_reward_error_std: s.final_reward_error_std,
                                steps_mean: s.steps_mean,
                            },
                        )
                    })
                    .collect(),
                claims: c.claims.iter().map(|x| (x.name.as_str(), x)).collect(),
            })
            .collect(),
    }
}

/// The atlas as Markdown: a table per claim, rows = the other axes' values, columns = the
/// environments; each entry the ratio of means (claimed-better over baseline) with a mark:
/// ✓ holds (claimed direction, Holm p < 0.05), ✗ significant the other way, · neither.
pub fn render_atlas(spec: &SweepSpec, cells: &[CellResult]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for c in cells {
        for x in &c.claims {
            if !names.contains(&x.name.as_str()) {
                names.push(&x.name);
            }
        }
    }
    let envs: Vec<String> = {
        let mut v: Vec<String> = Vec::new();
        for c in cells {
            let e = c.cell.env.name().to_string();
            if !v.contains(&e) {
                v.push(e);
            }
        }
        v
    };
    let row_of = |c: &CellResult| {
        let r: Vec<String> = c
            .cell
            .labels
            .iter()
            .filter(|(a, _)| a != "env")
            .map(|(a, v)| format!("{a}={v}"))
            .collect();
        if r.is_empty() {
            "all".to_string()
        } else {
            r.join(" ")
        }
    };
    let mut rows: Vec<String> = Vec::new();
    for c in cells {
        let r = row_of(c);
        if !rows.contains(&r) {
            rows.push(r);
        }
    }
    let mut out = format!(
        "# Claims atlas: {} cells, {} seeds each, Holm over {} tests\n\n\
         Entries: mean final feature error of the claimed-better strategy over its baseline \
         (for `worst` and `>`: the claimed-worse over the other); ✓ holds (claimed direction, \
         Holm-corrected p < 0.05), ✗ significant the other way, · not significant.\n\n",
        cells.len(),
        spec.seeds,
        cells.iter().map(|c| c.claims.len()).sum::<usize>()
    );
    for name in names {
        let _ = writeln!(out, "## {name}\n");
        let _ = writeln!(out, "| | {} |", envs.join(" | "));
        let _ = writeln!(out, "|---|{}", "---|".repeat(envs.len()));
        for r in &rows {
            let mut line = format!("| {r} |");
            for e in &envs {
                let entry = cells
                    .iter()
                    .find(|c| c.cell.env.name() == e && &row_of(c) == r)
                    .and_then(|c| c.claims.iter().find(|x| x.name == name))
                    .map_or("-".to_string(), |x| {
                        let mark = if x.holds {
                            "✓"
                        } else if x.p_holm < claims::ALPHA {
                            "✗"
                        } else {
                            "·"
                        };
                        format!("{:.2} {mark}", x.ratio)
                    });
                let _ = write!(line, " {entry} |");
            }
            let _ = writeln!(out, "{line}");
        }
        out.push('\n');
    }
    out
}
