//! Fitting the Gaussian mixture with linfa, and evaluating it ourselves.
//!
//! linfa-clustering 0.8.1 pitfalls this file works around (read from its source):
//! - `n_runs > 1` continues EM from the previous run's state instead of re-initialising, so
//!   we do our own independent restarts, each with its own named seed stream.
//! - `fit` returns `Err(NotConverged)` instead of a best-effort model when EM has not met the
//!   tolerance within `max_n_iterations`; such a restart counts as failed.
//! - linfa's E-step computes `ln(sum(exp(.)))` without subtracting the maximum, so its
//!   responsibilities become NaN for a point far from every component (and `predict` then
//!   panics in `argmax().unwrap()`). We therefore never call `predict`/`predict_proba`:
//!   assignment and log-likelihood use [`Mixture`], which works in log space with our own
//!   Cholesky factors.

use linfa::DatasetBase;
use linfa::traits::Fit;
use linfa_clustering::GaussianMixtureModel;
use ndarray::Array2;

use super::linalg::{DIM, LN_2PI, Mat7, cholesky, half_log_det, log_sum_exp, mahalanobis_sq};
use super::{DiscretiseError, DiscretiseParams, MatrixName, RestartOutcome, RestartReport};
use ilirl_core::seed;

/// How many times the regularisation is multiplied by [`REG_ESCALATION_FACTOR`] after every
/// restart at the current level failed (so at most `restarts * (1 + MAX_REG_ESCALATIONS)` fits).
/// Three steps of 10x take the default 1e-4 rad^2 to 0.1 rad^2, i.e. ~0.3 rad standard
/// deviation: beyond that the components would blur across a joint's range and the
/// discretisation would no longer mean anything, so we stop and report an error instead.
pub const MAX_REG_ESCALATIONS: u32 = 3;

/// Factor applied to the regularisation at each escalation.
pub const REG_ESCALATION_FACTOR: f64 = 10.0;

/// One mixture component prepared for evaluation.
#[derive(Debug, Clone)]
struct Component {
    mean: [f64; DIM],
    chol: Mat7,
    /// ln w - 0.5 d ln(2 pi) - 0.5 ln det S: everything in ln(w N(x)) that does not depend on x.
    log_norm: f64,
}

/// A mixture ready for log-space evaluation. Components whose covariance is not positive
/// definite are `None` and get density zero (only possible when [`Mixture::lenient`] is fed
/// hand-edited data; [`Mixture::strict`] rejects them).
#[derive(Debug, Clone)]
pub(crate) struct Mixture {
    components: Vec<Option<Component>>,
}

impl Mixture {
    fn component(mean: &[f64; DIM], cov: &Mat7, weight: f64) -> Option<Component> {
        let chol = cholesky(cov).ok()?;
        let log_norm = weight.ln() - 0.5 * DIM as f64 * LN_2PI - half_log_det(&chol);
        Some(Component {
            mean: *mean,
            chol,
            log_norm,
        })
    }

    /// Every covariance must be positive definite.
    pub(crate) fn strict(
        means: &[[f64; DIM]],
        covs: &[Mat7],
        weights: &[f64],
    ) -> Result<Mixture, DiscretiseError> {
        let mut components = Vec::with_capacity(means.len());
        for (k, ((m, c), &w)) in means.iter().zip(covs).zip(weights).enumerate() {
            match cholesky(c) {
                Ok(_) => components.push(Self::component(m, c, w)),
                Err(e) => {
                    return Err(DiscretiseError::NotPositiveDefinite {
                        matrix: MatrixName::Covariance { component: k },
                        pivot: e.pivot,
                        value: e.value,
                    });
                }
            }
        }
        Ok(Mixture { components })
    }

    /// Components that cannot be factorised get zero density instead of an error, so that
    /// lookups on a (possibly hand-edited) [`super::Discretisation`] never fail or panic.
    pub(crate) fn lenient(means: &[[f64; DIM]], covs: &[Mat7], weights: &[f64]) -> Mixture {
        let components = means
            .iter()
            .zip(covs)
            .zip(weights)
            .map(|((m, c), &w)| Self::component(m, c, w))
            .collect();
        Mixture { components }
    }

    /// ln(w_k N(x; mu_k, S_k)) for every k, written into `out` (length = number of components).
    fn weighted_log_probs(&self, x: &[f64; DIM], out: &mut Vec<f64>) {
        out.clear();
        for c in &self.components {
            out.push(match c {
                Some(c) => {
                    let mut r = [0.0; DIM];
                    for i in 0..DIM {
                        r[i] = x[i] - c.mean[i];
                    }
                    c.log_norm - 0.5 * mahalanobis_sq(&c.chol, &r)
                }
                None => f64::NEG_INFINITY,
            });
        }
    }

    /// Most likely component of `x` (largest posterior responsibility, which has the same
    /// argmax as ln(w_k N_k(x)), so no normalisation is needed); ties go to the lowest index.
    /// Uses `scratch` to avoid allocating per sample.
    pub(crate) fn assign_with(&self, x: &[f64; DIM], scratch: &mut Vec<f64>) -> usize {
        self.weighted_log_probs(x, scratch);
        let mut best = 0;
        let mut best_v = f64::NEG_INFINITY;
        for (k, &v) in scratch.iter().enumerate() {
            // Strict `>`: the first maximum wins, which is the documented tie rule.
            if v > best_v {
                best = k;
                best_v = v;
            }
        }
        best
    }

    /// ln p(x) = ln sum_k w_k N(x; mu_k, S_k).
    pub(crate) fn log_density_with(&self, x: &[f64; DIM], scratch: &mut Vec<f64>) -> f64 {
        self.weighted_log_probs(x, scratch);
        log_sum_exp(scratch)
    }

    /// Mean of ln p(x) over the rows of `data`.
    fn mean_log_likelihood(&self, data: &[[f64; DIM]]) -> f64 {
        let mut scratch = Vec::with_capacity(self.components.len());
        let total: f64 = data
            .iter()
            .map(|x| self.log_density_with(x, &mut scratch))
            .sum();
        total / data.len() as f64
    }
}

/// The kept fit.
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub means: Vec<[f64; DIM]>,
    pub covariances: Vec<Mat7>,
    pub weights: Vec<f64>,
    pub log_likelihood: f64,
    pub reg_covariance: f64,
    pub mixture: Mixture,
}

/// One linfa fit; `Err` carries the text reported for a failed restart.
fn fit_once(
    records: &Array2<f64>,
    data: &[[f64; DIM]],
    params: &DiscretiseParams,
    reg: f64,
    rng: seed::Rng,
) -> Result<Fitted, String> {
    let dataset = DatasetBase::from(records.view());
    let model = GaussianMixtureModel::<f64>::params(params.components)
        .n_runs(1)
        .reg_covariance(reg)
        .tolerance(params.tolerance)
        .max_n_iterations(params.max_iterations)
        .with_rng(rng)
        .fit(&dataset)
        .map_err(|e| e.to_string())?;

    let k = params.components;
    let (m, c, w) = (model.means(), model.covariances(), model.weights());
    if m.dim() != (k, DIM) || c.dim() != (k, DIM, DIM) || w.len() != k {
        return Err(format!(
            "linfa returned arrays of unexpected shape: means {:?}, covariances {:?}, weights {}",
            m.dim(),
            c.dim(),
            w.len()
        ));
    }
    let means: Vec<[f64; DIM]> = (0..k).map(|i| std::array::from_fn(|a| m[[i, a]])).collect();
    let covariances: Vec<Mat7> = (0..k)
        .map(|i| std::array::from_fn(|a| std::array::from_fn(|b| c[[i, a, b]])))
        .collect();
    let weights: Vec<f64> = w.to_vec();
    let finite = means.iter().flatten().all(|v| v.is_finite())
        && covariances
            .iter()
            .flatten()
            .flatten()
            .all(|v| v.is_finite())
        && weights.iter().all(|v| v.is_finite() && *v > 0.0);
    if !finite {
        return Err("linfa returned non-finite means, covariances or weights".to_string());
    }
    let mixture = Mixture::strict(&means, &covariances, &weights).map_err(|e| e.to_string())?;
    let log_likelihood = mixture.mean_log_likelihood(data);
    if !log_likelihood.is_finite() {
        return Err(format!(
            "mean log-likelihood of the fit is {log_likelihood}"
        ));
    }
    Ok(Fitted {
        means,
        covariances,
        weights,
        log_likelihood,
        reg_covariance: reg,
        mixture,
    })
}

/// Independent restarts with regularisation escalation; keeps the fit with the highest mean
/// log-likelihood on `data` (ties: the earliest restart). Restart `a` (counted over all
/// escalation levels) uses `seed::stream(seed, "gmm", a)`, so results do not depend on how many
/// restarts failed before.
pub(crate) fn fit(
    data: &[[f64; DIM]],
    params: &DiscretiseParams,
    seed: u64,
    on_restart: &mut dyn FnMut(&RestartReport),
) -> Result<(Fitted, Vec<RestartReport>), DiscretiseError> {
    let records = Array2::from_shape_fn((data.len(), DIM), |(i, j)| data[i][j]);
    with_restarts(params, seed, on_restart, |reg, rng| {
        fit_once(&records, data, params, reg, rng).map(|f| {
            let ll = f.log_likelihood;
            (f, ll)
        })
    })
}

/// The restart and escalation loop, separate from linfa so that it can be tested with a fake
/// fit. `fit_one(reg, rng)` returns the fit and its mean log-likelihood, or an error text.
fn with_restarts<T>(
    params: &DiscretiseParams,
    seed: u64,
    on_restart: &mut dyn FnMut(&RestartReport),
    mut fit_one: impl FnMut(f64, seed::Rng) -> Result<(T, f64), String>,
) -> Result<(T, Vec<RestartReport>), DiscretiseError> {
    let mut reports = Vec::new();
    let mut last_error = String::new();
    let mut reg = params.reg_covariance;
    let mut attempt: usize = 0;
    for level in 0..=MAX_REG_ESCALATIONS {
        // From the base value each time, so that 1e-4 escalates to exactly 1e-3, 1e-2, 1e-1
        // rather than accumulating rounding.
        reg = params.reg_covariance * REG_ESCALATION_FACTOR.powi(level as i32);
        let mut best: Option<(T, f64)> = None;
        for restart in 0..params.restarts {
            let rng = seed::stream(seed, "gmm", attempt as u64);
            let outcome = match fit_one(reg, rng) {
                Ok((f, ll)) => {
                    if best.as_ref().is_none_or(|(_, b)| ll > *b) {
                        best = Some((f, ll));
                    }
                    RestartOutcome::Fitted { log_likelihood: ll }
                }
                Err(e) => {
                    last_error.clone_from(&e);
                    RestartOutcome::Failed { error: e }
                }
            };
            let report = RestartReport {
                attempt,
                restart,
                reg_covariance: reg,
                outcome,
            };
            on_restart(&report);
            reports.push(report);
            attempt += 1;
        }
        // Escalate only when the whole level failed: a larger regularisation blurs every
        // component, so it is a last resort, not something to mix with good fits.
        if let Some((b, _)) = best {
            return Ok((b, reports));
        }
    }
    Err(DiscretiseError::AllFitsFailed {
        attempts: attempt,
        max_reg_covariance: reg,
        last_error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    fn params(restarts: usize) -> DiscretiseParams {
        DiscretiseParams {
            restarts,
            reg_covariance: 1e-4,
            ..DiscretiseParams::default()
        }
    }

    #[test]
    fn escalates_only_after_a_whole_level_fails_and_keeps_the_best() {
        // Fails below 1e-2; above, the log-likelihood is the restart's first random draw.
        let mut draws = Vec::new();
        let (best, reports) = with_restarts(&params(3), 9, &mut |_| {}, |reg, mut rng| {
            let x: f64 = rng.r#gen();
            draws.push(x);
            if reg < 1e-2 {
                Err(format!("reg {reg}"))
            } else {
                Ok((x, x))
            }
        })
        .unwrap();
        assert_eq!(reports.len(), 9);
        assert_eq!(
            reports.iter().map(|r| r.reg_covariance).collect::<Vec<_>>(),
            vec![1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2]
        );
        let kept = draws[6..].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(best, kept);
        // Each attempt has its own stream.
        assert_eq!(draws[0], seed::stream(9, "gmm", 0).r#gen::<f64>());
        assert_eq!(draws[8], seed::stream(9, "gmm", 8).r#gen::<f64>());
    }

    #[test]
    fn ties_keep_the_earliest_and_exhaustion_reports_the_last_error() {
        let mut n = 0;
        let (first, _) = with_restarts(&params(3), 1, &mut |_| {}, |_, _| {
            n += 1;
            Ok((n, 0.5))
        })
        .unwrap();
        assert_eq!(first, 1);
        let err = with_restarts::<()>(&params(2), 1, &mut |_| {}, |reg, _| {
            Err(format!("at {reg:e}"))
        })
        .unwrap_err();
        let levels = 1 + MAX_REG_ESCALATIONS as usize;
        assert_eq!(
            err,
            DiscretiseError::AllFitsFailed {
                attempts: 2 * levels,
                max_reg_covariance: 1e-4 * 1e3,
                last_error: "at 1e-1".to_string()
            }
        );
    }
}
