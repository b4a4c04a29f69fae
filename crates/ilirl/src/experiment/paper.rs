//! `ilirl paper`: every table of the paper (its Tables 1-6 and the Monte-Carlo figures), run as
//! seven experiments (four environments, two suboptimal variants, one Monte-Carlo variant) whose
//! results the tables share, rendered as Markdown.

use std::fmt::Write as _;

use super::paper_fit::{self, PaperFit};
use super::run::{ExperimentParams, ExperimentResult};
use super::summary::{ExperimentSummary, StrategySummary};
use ilirl_core::teach::LearnerStart;

/// The teachers' columns (baseline first) and the learners' columns (baseline first).
pub const CIRL_STRATEGIES: [&str; 5] = ["random", "r-cirl", "p-cirl", "anti-r", "anti-p"];
pub const SPIRL_STRATEGIES: [&str; 4] = ["batch", "spirl-0.01", "spirl-0.1", "spirl-1"];

/// Settings of the paper run.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperParams {
    pub seeds: usize,
    pub seed: u64,
    /// Rollouts of the Monte-Carlo experiment.
    pub mc_rollouts: usize,
    /// Random transitions of the Monte-Carlo experiment.
    pub mc_slip: f64,
    pub learner_start: LearnerStart,
    pub tol: f64,
    /// Restrict to these environments (all when empty); the grid3 variants need grid3.
    pub envs: Vec<String>,
    /// The choices the paper leaves open, as a spec's single values (`normalise`, `expert`,
    /// `optimizer`, ...; see [`super::spec`]); empty for the defaults. `features` applies to
    /// the gridworlds only (Hanoi has its own).
    pub choices: Vec<(String, toml::Value)>,
}

/// The paper run's default reading of the learner's feature expectation: from every
/// demonstration's start (Algorithm 1 as written). Chosen with [`DEFAULT_NORMALISE`] by the
/// sweep `specs/paper-open-choices.toml` (README, "Which claims reproduce"): of its 32
/// configurations over the four environments, global + discount reproduces the most of the
/// paper's orderings (27 of 42) with the paper's own optimiser.
pub const DEFAULT_LEARNER_START: LearnerStart = LearnerStart::Global;

/// The paper run's default normalisation: feature expectations times (1 - gamma), in the
/// gradient and the errors, which puts the errors on the scale of the paper's tables.
pub const DEFAULT_NORMALISE: &str = "discount";

impl Default for PaperParams {
    fn default() -> Self {
        PaperParams {
            seeds: 200,
            seed: 0,
            mc_rollouts: 20,
            mc_slip: 0.2,
            learner_start: DEFAULT_LEARNER_START,
            tol: super::run::DEFAULT_TOL,
            envs: Vec::new(),
            choices: vec![("normalise".into(), DEFAULT_NORMALISE.into())],
        }
    }
}

impl PaperParams {
    /// The experiments, in table order, as unchecked parameters.
    pub fn experiments(&self) -> Vec<ExperimentParams> {
        let wanted = |e: &str| self.envs.is_empty() || self.envs.iter().any(|x| x == e);
        let strategies: Vec<String> = CIRL_STRATEGIES
            .iter()
            .chain(&SPIRL_STRATEGIES)
            .map(|s| s.to_string())
            .collect();
        let choices_for = |env: &str| {
            let kept: Vec<(String, toml::Value)> = self
                .choices
                .iter()
                .filter(|(a, _)| env != "hanoi" || a != "features")
                .cloned()
                .collect();
            super::spec::choices_text(&kept)
        };
        let base = |env: &str| ExperimentParams {
            choices: choices_for(env),
            strategies: strategies.clone(),
            seeds: self.seeds,
            seed: self.seed,
            tol: self.tol,
            learner_start: self.learner_start,
            ..ExperimentParams::new(env)
        };
        let mut out: Vec<ExperimentParams> = ["grid1", "grid2", "grid3", "hanoi"]
            .into_iter()
            .filter(|e| wanted(e))
            .map(base)
            .collect();
        if wanted("grid3") {
            out.push(ExperimentParams {
                suboptimal: 0.1,
                ..base("grid3")
            });
            out.push(ExperimentParams {
                suboptimal: 0.3,
                ..base("grid3")
            });
            out.push(ExperimentParams {
                slip: self.mc_slip,
                mc_rollouts: Some(self.mc_rollouts),
                ..base("grid3")
            });
        }
        out
    }
}

fn find<'a>(s: &'a ExperimentSummary, name: &str) -> Option<&'a StrategySummary> {
    s.strategies.iter().find(|x| x.strategy == name)
}

#[derive(Clone, Copy)]
enum Metric {
    Feature,
    Reward,
}

fn cell(s: Option<&StrategySummary>, metric: Metric) -> String {
    match (s, metric) {
        (Some(s), Metric::Feature) => format!(
            "{:.3} ± {:.3}",
            s.final_feature_error_mean, s.final_feature_error_std
        ),
        (Some(s), Metric::Reward) => format!(
            "{:.3} ± {:.3}",
            s.final_reward_error_mean, s.final_reward_error_std
        ),
        (None, _) => "-".into(),
    }
}

fn test_cell(s: Option<&StrategySummary>, metric: Metric) -> String {
    let t = s.and_then(|s| match metric {
        Metric::Feature => s.feature_test,
        Metric::Reward => s.reward_test,
    });
    match t {
        Some(t) => format!(
            "{:+.3} [{:+.3}, {:+.3}], {}",
            t.mean_diff,
            t.ci95_low,
            t.ci95_high,
            ilirl_core::stats::format_p(t.p_value, 1)
        ),
        None => "baseline".into(),
    }
}

fn table(
    out: &mut String,
    title: &str,
    rows: &[(String, &ExperimentSummary)],
    columns: &[&str],
    metric: Metric,
) {
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(out, "### {title}\n");
    let _ = writeln!(out, "| | {} |", columns.join(" | "));
    let _ = writeln!(out, "|---|{}", "---|".repeat(columns.len()));
    for (label, s) in rows {
        let cells: Vec<String> = columns.iter().map(|c| cell(find(s, c), metric)).collect();
        let _ = writeln!(out, "| {label} | {} |", cells.join(" | "));
    }
    let matched = if columns[0] == "batch" {
        " after the same number of steps as each SPIRL run"
    } else {
        ""
    };
    let _ = writeln!(
        out,
        "\nPaired difference to {}{matched} (mean [95% CI], two-sided p):\n",
        columns[0]
    );
    let _ = writeln!(out, "| | {} |", columns[1..].join(" | "));
    let _ = writeln!(out, "|---|{}", "---|".repeat(columns.len() - 1));
    for (label, s) in rows {
        let cells: Vec<String> = columns[1..]
            .iter()
            .map(|c| test_cell(find(s, c), metric))
            .collect();
        let _ = writeln!(out, "| {label} | {} |", cells.join(" | "));
    }
    out.push('\n');
}

/// Render the paper's tables from the summaries of [`PaperParams::experiments`].
pub fn render_tables(summaries: &[ExperimentSummary]) -> String {
    let plain =
        |s: &&ExperimentSummary| s.suboptimal == 0.0 && s.slip == 0.0 && s.mc_rollouts.is_none();
    let label_env = |s: &ExperimentSummary| match s.env.as_str() {
        "grid1" => "Grid 1".to_string(),
        "grid2" => "Grid 2".to_string(),
        "grid3" => "Grid 3".to_string(),
        "hanoi" => "Hanoi".to_string(),
        other => other.to_string(),
    };
    let main: Vec<(String, &ExperimentSummary)> = summaries
        .iter()
        .filter(plain)
        .map(|s| (label_env(s), s))
        .collect();
    let grid3: Vec<(String, &ExperimentSummary)> = main
        .iter()
        .filter(|(_, s)| s.env == "grid3")
        .map(|(l, s)| (l.clone(), *s))
        .collect();
    let sub: Vec<(String, &ExperimentSummary)> = summaries
        .iter()
        .filter(|s| s.env == "grid3" && s.slip == 0.0 && s.mc_rollouts.is_none())
        .map(|s| (format!("{:.0} %", s.suboptimal * 100.0), s))
        .collect();
    let mc: Vec<(String, &ExperimentSummary)> = summaries
        .iter()
        .filter(|s| s.mc_rollouts.is_some())
        .map(|s| {
            (
                format!(
                    "{}, {:.0} % random moves, {} rollouts",
                    label_env(s),
                    s.slip * 100.0,
                    s.mc_rollouts.unwrap_or(0)
                ),
                s,
            )
        })
        .collect();
    let mut out = String::new();
    table(
        &mut out,
        "Table 1. CIRL: final feature-expectation error",
        &main,
        &CIRL_STRATEGIES,
        Metric::Feature,
    );
    table(
        &mut out,
        "Table 2. SPIRL: final feature-expectation error",
        &main,
        &SPIRL_STRATEGIES,
        Metric::Feature,
    );
    table(
        &mut out,
        "Table 3. CIRL: final expected-reward error",
        &grid3,
        &CIRL_STRATEGIES,
        Metric::Reward,
    );
    table(
        &mut out,
        "Table 4. SPIRL: final expected-reward error",
        &grid3,
        &SPIRL_STRATEGIES,
        Metric::Reward,
    );
    table(
        &mut out,
        "Table 5. CIRL: feature error with suboptimal demonstrations",
        &sub,
        &CIRL_STRATEGIES,
        Metric::Feature,
    );
    table(
        &mut out,
        "Table 6. SPIRL: feature error with suboptimal demonstrations",
        &sub,
        &SPIRL_STRATEGIES,
        Metric::Feature,
    );
    table(
        &mut out,
        "Figure 6. CIRL with Monte-Carlo feature expectations",
        &mc,
        &CIRL_STRATEGIES,
        Metric::Feature,
    );
    table(
        &mut out,
        "Figure 7. SPIRL with Monte-Carlo feature expectations",
        &mc,
        &SPIRL_STRATEGIES,
        Metric::Feature,
    );
    let fits: Vec<PaperFit> = summaries.iter().filter_map(paper_fit::fit).collect();
    if let Some(f) = PaperFit::combine(&fits) {
        let skipped = if f.skipped_values > 0 {
            format!(" ({} more left out: our mean is not > 0)", f.skipped_values)
        } else {
            String::new()
        };
        let _ = writeln!(
            out,
            "### Fit to the paper's tables\n\nMean |ln(ours / paper)| over {} published values \
             of Tables 1-6 (read in units of 1e-2){skipped}: {:.2}; ours are x{:.2} the paper's \
             (geometric mean); {} of the paper's {} orderings reproduced (pairs of strategies \
             within a published row).\n",
            f.published_values,
            f.mean_abs_log_ratio,
            f.mean_log_ratio.exp(),
            f.orderings_reproduced,
            f.orderings
        );
    }
    out
}

/// Keep the results' summaries only (the paper run drops per-seed histories once summarised).
pub fn summaries(results: &[ExperimentResult]) -> Vec<ExperimentSummary> {
    results.iter().map(super::summary::summarise).collect()
}
