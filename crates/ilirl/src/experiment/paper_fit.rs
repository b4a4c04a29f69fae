//! The distance between one experiment's results and the paper's published Tables 1-6.
//!
//! The tables give mean final errors in units of 1e-2 (Tables 3 and 4, the expected-reward
//! error, give no unit; we read them in the same 1e-2). A published value applies to an
//! experiment of the same environment and fraction of random actions, with exact feature
//! expectations and deterministic moves, for every strategy the experiment ran. The fit is the
//! mean over those values of |ln(ours / paper)| (0: every value equal; ln 2 = 0.69: a factor 2
//! off on average), and the paper's orderings: every pair of strategies of one published row
//! whose means differ, counted as reproduced when our means are in the same order.
//!
//! The values are transcribed from the paper's LaTeX source (Tables 1-6); Table 5's and 6's
//! 0 % rows repeat Tables 1's and 2's Grid 3 rows and are counted once.

use serde::Serialize;

use super::summary::ExperimentSummary;

/// Which error a published value is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    Feature,
    Reward,
}

/// One published row: a table, an environment and a fraction of random actions, and the mean
/// error per strategy (in units of 1e-2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PublishedRow {
    pub table: u8,
    pub env: &'static str,
    pub suboptimal: f64,
    pub metric: Metric,
    pub means: &'static [(&'static str, f64)],
}

const CIRL: [&str; 3] = ["random", "r-cirl", "p-cirl"];
const SPIRL: [&str; 4] = ["batch", "spirl-0.01", "spirl-0.1", "spirl-1"];

const fn row(
    table: u8,
    env: &'static str,
    suboptimal: f64,
    metric: Metric,
    means: &'static [(&'static str, f64)],
) -> PublishedRow {
    PublishedRow {
        table,
        env,
        suboptimal,
        metric,
        means,
    }
}

/// The paper's Tables 1-6 (means only; the tables' ± are standard deviations over their seeds).
pub const PUBLISHED: [PublishedRow; 14] = [
    row(
        1,
        "grid1",
        0.0,
        Metric::Feature,
        &[(CIRL[0], 5.3), (CIRL[1], 2.9), (CIRL[2], 3.0)],
    ),
    row(
        1,
        "grid2",
        0.0,
        Metric::Feature,
        &[(CIRL[0], 4.4), (CIRL[1], 2.5), (CIRL[2], 2.3)],
    ),
    row(
        1,
        "grid3",
        0.0,
        Metric::Feature,
        &[(CIRL[0], 4.7), (CIRL[1], 2.2), (CIRL[2], 2.3)],
    ),
    row(
        1,
        "hanoi",
        0.0,
        Metric::Feature,
        &[(CIRL[0], 5.2), (CIRL[1], 4.0), (CIRL[2], 4.0)],
    ),
    row(
        2,
        "grid1",
        0.0,
        Metric::Feature,
        &[
            (SPIRL[0], 5.2),
            (SPIRL[1], 2.6),
            (SPIRL[2], 2.8),
            (SPIRL[3], 3.4),
        ],
    ),
    row(
        2,
        "grid2",
        0.0,
        Metric::Feature,
        &[
            (SPIRL[0], 4.4),
            (SPIRL[1], 2.3),
            (SPIRL[2], 2.3),
            (SPIRL[3], 2.4),
        ],
    ),
    row(
        2,
        "grid3",
        0.0,
        Metric::Feature,
        &[
            (SPIRL[0], 4.7),
            (SPIRL[1], 2.1),
            (SPIRL[2], 2.2),
            (SPIRL[3], 2.6),
        ],
    ),
    row(
        2,
        "hanoi",
        0.0,
        Metric::Feature,
        &[
            (SPIRL[0], 5.0),
            (SPIRL[1], 2.8),
            (SPIRL[2], 3.3),
            (SPIRL[3], 4.0),
        ],
    ),
    row(
        3,
        "grid3",
        0.0,
        Metric::Reward,
        &[(CIRL[0], 3.7), (CIRL[1], 3.0), (CIRL[2], 3.0)],
    ),
    row(
        4,
        "grid3",
        0.0,
        Metric::Reward,
        &[
            (SPIRL[0], 3.8),
            (SPIRL[1], 2.9),
            (SPIRL[2], 3.0),
            (SPIRL[3], 3.2),
        ],
    ),
    row(
        5,
        "grid3",
        0.1,
        Metric::Feature,
        &[(CIRL[0], 5.6), (CIRL[1], 2.3), (CIRL[2], 2.4)],
    ),
    row(
        5,
        "grid3",
        0.3,
        Metric::Feature,
        &[(CIRL[0], 8.9), (CIRL[1], 2.5), (CIRL[2], 2.5)],
    ),
    row(
        6,
        "grid3",
        0.1,
        Metric::Feature,
        &[
            (SPIRL[0], 4.8),
            (SPIRL[1], 2.1),
            (SPIRL[2], 2.2),
            (SPIRL[3], 2.5),
        ],
    ),
    row(
        6,
        "grid3",
        0.3,
        Metric::Feature,
        &[
            (SPIRL[0], 14.0),
            (SPIRL[1], 6.3),
            (SPIRL[2], 6.4),
            (SPIRL[3], 7.5),
        ],
    ),
];

/// The paper's unit: its tables give errors times 100.
pub const PAPER_UNIT: f64 = 1e-2;

/// How close one experiment is to the paper's tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperFit {
    /// Published values compared (strategies the experiment ran, in rows that apply to it).
    pub published_values: usize,
    /// Mean over them of |ln(ours / paper)|.
    pub mean_abs_log_ratio: f64,
    /// Mean over them of ln(ours / paper): the common scale offset (exp of it: how many times
    /// larger ours are, as a geometric mean).
    pub mean_log_ratio: f64,
    /// Published values left out because our mean is not a number > 0 (a mean expected-reward
    /// error can be negative: the learner out-earns a soft expert under w*).
    pub skipped_values: usize,
    /// Pairs of strategies of one row whose published means differ.
    pub orderings: usize,
    /// Of those, the pairs our means put in the same order.
    pub orderings_reproduced: usize,
}

impl PaperFit {
    /// Combine the fits of several experiments (one configuration over several environments):
    /// the mean over every value compared, the orderings summed.
    pub fn combine(fits: &[PaperFit]) -> Option<PaperFit> {
        let n: usize = fits.iter().map(|f| f.published_values).sum();
        if n == 0 {
            return None;
        }
        let weighted = |g: fn(&PaperFit) -> f64| {
            fits.iter()
                .map(|f| g(f) * f.published_values as f64)
                .sum::<f64>()
                / n as f64
        };
        Some(PaperFit {
            published_values: n,
            mean_abs_log_ratio: weighted(|f| f.mean_abs_log_ratio),
            mean_log_ratio: weighted(|f| f.mean_log_ratio),
            skipped_values: fits.iter().map(|f| f.skipped_values).sum(),
            orderings: fits.iter().map(|f| f.orderings).sum(),
            orderings_reproduced: fits.iter().map(|f| f.orderings_reproduced).sum(),
        })
    }
}

/// The published rows that apply to `s` (none for Monte-Carlo or stochastic moves, which the
/// paper shows as figures only).
pub fn rows_for(s: &ExperimentSummary) -> Vec<&'static PublishedRow> {
    if s.slip != 0.0 || s.mc_rollouts.is_some() {
        return Vec::new();
    }
    PUBLISHED
        .iter()
        .filter(|r| r.env == s.env && (r.suboptimal - s.suboptimal).abs() < 1e-12)
        .collect()
}

/// The fit of `s` to the paper, or `None` when no published value applies (another
/// environment, a variant the paper only plots, or none of the tables' strategies run).
/// Values where our mean is not a finite number > 0 have no ratio: they are counted in
/// `skipped_values` and left out of the distance, but still count in the orderings.
pub fn fit(s: &ExperimentSummary) -> Option<PaperFit> {
    let mut log_sum = 0.0;
    let mut signed_sum = 0.0;
    let mut values = 0usize;
    let mut skipped = 0usize;
    let mut orderings = 0usize;
    let mut reproduced = 0usize;
    for row in rows_for(s) {
        let ours: Vec<(f64, f64)> = row
            .means
            .iter()
            .filter_map(|&(name, paper)| {
                let st = s.strategies.iter().find(|x| x.strategy == name)?;
                let mean = match row.metric {
                    Metric::Feature => st.final_feature_error_mean,
                    Metric::Reward => st.final_reward_error_mean,
                };
                Some((mean, paper * PAPER_UNIT))
            })
            .collect();
        for &(mine, paper) in &ours {
            if mine.is_finite() && mine > 0.0 {
                let r = (mine / paper).ln();
                log_sum += r.abs();
                signed_sum += r;
                values += 1;
            } else {
                skipped += 1;
            }
        }
        for (i, &(a, pa)) in ours.iter().enumerate() {
            for &(b, pb) in &ours[i + 1..] {
                if pa == pb {
                    continue;
                }
                orderings += 1;
                if (a < b) == (pa < pb) && a != b {
                    reproduced += 1;
                }
            }
        }
    }
    (values > 0).then(|| PaperFit {
        published_values: values,
        mean_abs_log_ratio: log_sum / values as f64,
        mean_log_ratio: signed_sum / values as f64,
        skipped_values: skipped,
        orderings,
        orderings_reproduced: reproduced,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::summary::StrategySummary;

    fn strategy(name: &str, feature: f64, reward: f64) -> StrategySummary {
        StrategySummary {
            strategy: name.into(),
            baseline: None,
            steps_mean: 0.0,
            final_feature_error_mean: feature,
            final_feature_error_std: 0.0,
            final_reward_error_mean: reward,
            final_reward_error_std: 0.0,
            baseline_feature_error_mean: None,
            p_value: None,
            feature_test: None,
            reward_test: None,
            feature_error_curve_mean: Vec::new(),
            feature_error_curve_std: Vec::new(),
            reward_error_curve_mean: Vec::new(),
            reward_error_curve_std: Vec::new(),
            final_feature_errors: Vec::new(),
            final_reward_errors: Vec::new(),
        }
    }

    fn summary(env: &str, suboptimal: f64, strategies: Vec<StrategySummary>) -> ExperimentSummary {
        ExperimentSummary {
            env: env.into(),
            suboptimal,
            slip: 0.0,
            mc_rollouts: None,
            learner_start: "minibatch",
            n_demos: 0,
            horizon: 0,
            strategies,
        }
    }

    #[test]
    fn the_papers_own_numbers_fit_exactly_and_reproduce_every_ordering() {
        let s = summary(
            "grid3",
            0.0,
            vec![
                strategy("random", 0.047, 0.037),
                strategy("r-cirl", 0.022, 0.030),
                strategy("p-cirl", 0.023, 0.030),
            ],
        );
        let f = fit(&s).unwrap();
        // Tables 1 and 3: three values each.
        assert_eq!(f.published_values, 6);
        assert!(f.mean_abs_log_ratio < 1e-12, "{f:?}");
        // Table 1: three ordered pairs; Table 3: r-cirl = p-cirl there, two pairs.
        assert_eq!(f.orderings, 5);
        assert_eq!(f.orderings_reproduced, 5);
    }

    #[test]
    fn a_factor_two_everywhere_is_ln_2_and_a_reversed_order_counts_zero() {
        let s = summary(
            "grid1",
            0.0,
            vec![
                strategy("random", 0.053 / 2.0, 1.0),
                strategy("r-cirl", 0.029 * 2.0, 1.0),
                strategy("p-cirl", 0.030 * 2.0, 1.0),
            ],
        );
        let f = fit(&s).unwrap();
        assert_eq!(f.published_values, 3);
        assert!((f.mean_abs_log_ratio - 2f64.ln()).abs() < 1e-12);
        // Half too low once, twice too high twice: the offset is ln 2 / 3.
        assert!((f.mean_log_ratio - 2f64.ln() / 3.0).abs() < 1e-12);
        // Paper: r-cirl < p-cirl < random. Ours: random < r-cirl < p-cirl: only r < p agrees.
        assert_eq!((f.orderings, f.orderings_reproduced), (3, 1));
    }

    #[test]
    fn variants_the_paper_only_plots_have_no_fit() {
        let mut s = summary("grid3", 0.0, vec![strategy("random", 0.05, 0.05)]);
        s.mc_rollouts = Some(20);
        assert!(fit(&s).is_none());
        let s = summary("grid3", 0.2, vec![strategy("random", 0.05, 0.05)]);
        assert!(fit(&s).is_none());
        let s = summary("grid1", 0.0, vec![strategy("omniscient", 0.05, 0.05)]);
        assert!(fit(&s).is_none());
    }

    #[test]
    fn a_negative_mean_reward_error_is_skipped_not_fitted() {
        let s = summary(
            "grid3",
            0.0,
            vec![
                strategy("random", 0.047, -0.01),
                strategy("r-cirl", 0.022, 0.03),
            ],
        );
        let f = fit(&s).unwrap();
        assert_eq!((f.published_values, f.skipped_values), (3, 1));
        // Table 1's pair agrees; Table 3's (random above r-cirl) does not: -0.01 < 0.03.
        assert_eq!((f.orderings, f.orderings_reproduced), (2, 1));
    }

    #[test]
    fn combined_fits_weigh_by_values() {
        let a = PaperFit {
            published_values: 3,
            mean_abs_log_ratio: 1.0,
            mean_log_ratio: -1.0,
            skipped_values: 1,
            orderings: 3,
            orderings_reproduced: 1,
        };
        let b = PaperFit {
            published_values: 1,
            mean_abs_log_ratio: 3.0,
            mean_log_ratio: 3.0,
            skipped_values: 0,
            orderings: 0,
            orderings_reproduced: 0,
        };
        let c = PaperFit::combine(&[a, b]).unwrap();
        assert_eq!(c.published_values, 4);
        assert!((c.mean_abs_log_ratio - 1.5).abs() < 1e-12);
        assert!(c.mean_log_ratio.abs() < 1e-12);
        assert_eq!(c.skipped_values, 1);
        assert_eq!((c.orderings, c.orderings_reproduced), (3, 1));
        assert!(PaperFit::combine(&[]).is_none());
    }
}
