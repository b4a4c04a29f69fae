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
use super::paper_fit::{self, PaperFit};
use super::run::{Experiment, ExperimentParams, apply_cell, run};
use super::spec::{Cell, SweepSpec};
use super::summary::{ExperimentSummary, summarise};

/// One cell's outcome.
#[derive(Debug, Clone)]
pub struct CellResult {
    pub cell: Cell,
    pub summary: ExperimentSummary,
    pub claims: Vec<Claim>,
    /// Distance to the paper's Tables 1-6 (`None` where no published value applies).
    pub paper_fit: Option<PaperFit>,
}

/// The validated experiment of `cell`.
pub fn cell_experiment(spec: &SweepSpec, cell: &Cell) -> anyhow::Result<Experiment> {
    let mut e = ExperimentParams {
        env: cell.env.clone(),
        strategies: spec.strategies.clone(),
        seeds: spec.seeds,
        seed: spec.seed,
        tol: spec.tol,
        suboptimal: cell.suboptimal,
        slip: cell.slip,
        mc_rollouts: cell.mc_rollouts,
        learner_start: cell.learner_start,
        keep_weights: false,
        ..ExperimentParams::new(&cell.env)
    }
    .check()?;
    cell.optimizer.check().context("optimizer")?;
    apply_cell(&mut e, cell);
    Ok(e)
}

/// Every cell's experiment, validated (tasks built once and dropped) before any training.
pub fn experiments(spec: &SweepSpec) -> anyhow::Result<Vec<Experiment>> {
    spec.cells
        .iter()
        .map(|cell| {
            let e = cell_experiment(spec, cell)?;
            e.build_task()
                .with_context(|| format!("cell {}", cell.name()))?;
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
        let paper_fit = paper_fit::fit(&summary);
        cells.push(CellResult {
            cell: cell.clone(),
            summary,
            claims,
            paper_fit,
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
    /// The configurations (the cells' non-env axis values) ranked by their fit to the paper's
    /// tables over every environment they ran, best first.
    pub paper_fit_ranking: Vec<ConfigFit>,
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
    pub paper_fit: Option<PaperFit>,
}

/// One configuration's fit to the paper, over the environments it ran.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigFit {
    /// The non-env axis values (`all` when env is the only axis).
    pub config: String,
    /// The environments whose cells had published values.
    pub envs: Vec<String>,
    #[serde(flatten)]
    pub fit: PaperFit,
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
                paper_fit: c.paper_fit,
            })
            .collect(),
        paper_fit_ranking: config_fits(cells),
    }
}

/// A cell's row in the atlas tables: its non-env axis values, `all` when env is the only axis.
pub fn config_of(c: &CellResult) -> String {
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
}

/// Each configuration's fit over its environments ([`PaperFit::combine`]), best (lowest mean
/// |ln ratio|) first; ties keep the cells' order.
pub fn config_fits(cells: &[CellResult]) -> Vec<ConfigFit> {
    let mut configs: Vec<(String, Vec<String>, Vec<PaperFit>)> = Vec::new();
    for c in cells {
        let Some(fit) = c.paper_fit else { continue };
        let config = config_of(c);
        let env = c.summary.env.clone();
        match configs.iter_mut().find(|(k, _, _)| *k == config) {
            Some((_, envs, fits)) => {
                envs.push(env);
                fits.push(fit);
            }
            None => configs.push((config, vec![env], vec![fit])),
        }
    }
    let mut out: Vec<ConfigFit> = configs
        .into_iter()
        .filter_map(|(config, envs, fits)| {
            PaperFit::combine(&fits).map(|fit| ConfigFit { config, envs, fit })
        })
        .collect();
    out.sort_by(|a, b| {
        a.fit
            .mean_abs_log_ratio
            .total_cmp(&b.fit.mean_abs_log_ratio)
    });
    out
}

/// The Markdown lines naming the best-fitting cell and configurations.
fn render_fit(cells: &[CellResult]) -> String {
    let mut out = String::new();
    let best_cell = cells
        .iter()
        .filter_map(|c| c.paper_fit.map(|f| (c, f)))
        .min_by(|a, b| a.1.mean_abs_log_ratio.total_cmp(&b.1.mean_abs_log_ratio));
    let Some((cell, fit)) = best_cell else {
        out.push_str(
            "## Fit to the paper\n\nNo cell has values in the paper's Tables 1-6 (those cover \
             grid1-3 and hanoi with exact feature expectations and deterministic moves).\n\n",
        );
        return out;
    };
    let _ = writeln!(
        out,
        "## Fit to the paper\n\nMean |ln(ours / paper)| over the published values of Tables \
         1-6 (read in units of 1e-2) a cell's strategies cover, and the paper's orderings \
         (pairs of strategies within a published row) its means reproduce. 0 is a perfect \
         fit; ln 2 = 0.69 a factor 2 off on average.\n"
    );
    let _ = writeln!(
        out,
        "Best-fitting cell: **{}** ({}): {:.2} over {} values, {} of {} orderings.\n",
        if cell.cell.labels.is_empty() {
            "the only cell".to_string()
        } else {
            cell.cell.name()
        },
        cell.summary.env,
        fit.mean_abs_log_ratio,
        fit.published_values,
        fit.orderings_reproduced,
        fit.orderings
    );
    let ranking = config_fits(cells);
    let most_envs = ranking.iter().map(|f| f.envs.len()).max().unwrap_or(0);
    if let Some(best) = ranking.iter().find(|f| f.envs.len() == most_envs) {
        let _ = writeln!(
            out,
            "Best-fitting configuration over {most_envs} environment(s) ({}): **{}**: {:.2} \
             over {} values, ours x{:.2} the paper's (geometric mean), {} of {} orderings.\n",
            best.envs.join(", "),
            best.config,
            best.fit.mean_abs_log_ratio,
            best.fit.published_values,
            best.fit.mean_log_ratio.exp(),
            best.fit.orderings_reproduced,
            best.fit.orderings
        );
    }
    let _ = writeln!(
        out,
        "| configuration | environments | mean abs ln ratio | scale (ours / paper) | values | orderings reproduced |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    const SHOWN: usize = 10;
    for f in ranking.iter().take(SHOWN) {
        let skipped = if f.fit.skipped_values > 0 {
            format!(" (+{} not > 0)", f.fit.skipped_values)
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} | {:.2} | {}{skipped} | {} of {} |",
            f.config,
            f.envs.join(", "),
            f.fit.mean_abs_log_ratio,
            f.fit.mean_log_ratio.exp(),
            f.fit.published_values,
            f.fit.orderings_reproduced,
            f.fit.orderings
        );
    }
    if ranking.len() > SHOWN {
        let _ = writeln!(
            out,
            "\n({} more configurations in the atlas JSON's `paper_fit_ranking`.)",
            ranking.len() - SHOWN
        );
    }
    out.push('\n');
    out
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
            let e = c.cell.env_label().to_string();
            if !v.contains(&e) {
                v.push(e);
            }
        }
        v
    };
    let cell_rows: Vec<String> = cells.iter().map(config_of).collect();
    let mut rows: Vec<&String> = Vec::new();
    for r in &cell_rows {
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
                    .zip(&cell_rows)
                    .find(|(c, row)| c.cell.env_label() == e && row == r)
                    .and_then(|(c, _)| c.claims.iter().find(|x| x.name == name))
                    .map_or("-".to_string(), |x| {
                        format!("{:.2} {}", x.ratio, x.verdict().mark())
                    });
                let _ = write!(line, " {entry} |");
            }
            let _ = writeln!(out, "{line}");
        }
        out.push('\n');
    }
    out.push_str(&render_fit(cells));
    out
}
