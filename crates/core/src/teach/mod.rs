//! Teaching and self-paced learning: who chooses the next demonstrations, and the training loop
//! that feeds them to the online MaxEnt learner.
//!
//! - Teachers (CIRL, the teacher's side) order the fixed pool once, without looking at the
//!   learner: random (a fresh order per seed), R-CIRL (by reward <w*, mu_xi>, highest first),
//!   P-CIRL (by probability prod_t pi_w*(a_t|s_t), highest first) and their reversals, the
//!   anticurricula. One demonstration per step; each is given once.
//! - An omniscient teacher, as a reference upper bound, does what the paper's Section 4 says a
//!   teacher who sees the learner would do: at each step it gives the demonstration minimising
//!   ||w_{t+1} - w*||^2 given the learner's current w_t.
//! - SPIRL (the learner's side, Algorithm 3) takes at step t every remaining demonstration whose
//!   loss -sum_t gamma^t log pi_wt(a_t|s_t) is at most lambda, steps on their mean and removes
//!   them; when none qualifies, lambda grows by its update step until one does. lambda starts
//!   at 0, so the first step takes the easiest demonstrations, within one update step. A step
//!   too small to change lambda in f64 (spirl-1e-300) makes lambda the smallest loss itself,
//!   which is lambda + k * step rounded to f64 (see [`grow_lambda`]).
//! - The batch baseline steps on the whole pool every step, for as many steps as the pool has
//!   demonstrations.
//!
//! - w0 ~ U[-a, a]^d from the stream "w0" ([`initial_weights_in`]; a = 1, the default, is
//!   [`initial_weights`]). Who demonstrates is the task's [`Expert`]; how the learner steps
//!   and what it reports are [`TrainConfig`]'s optimizer, [`Normalise`] and `error_scale`.
//!
//! Pure: uses `mdp` and `irl`; must not import `experiment`, `io` or `cli`.

pub mod task;
pub mod train;

pub use task::{DemoPlan, Expert, Task};
pub use train::{FeatureEstimate, History, LearnerStart, Normalise, TrainConfig, train};

use rand::Rng;
use rand::seq::SliceRandom;

/// A teacher's fixed ordering rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Teacher {
    Random,
    /// R-CIRL: highest <w*, mu_xi> first.
    Reward,
    /// P-CIRL: highest log-probability under pi_w* first.
    Probability,
    AntiReward,
    AntiProbability,
}

/// A training strategy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strategy {
    Teacher(Teacher),
    /// Greedy teacher that sees w_t (reference upper bound).
    Omniscient,
    /// SPIRL with the given lambda update step.
    SelfPaced {
        lambda_step: f64,
    },
    /// Full-batch learner.
    Batch,
}

/// Why a strategy name or parameter is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TeachError {
    #[error(
        "unknown strategy {name:?}; expected one of random, r-cirl, p-cirl, anti-r, anti-p, omniscient, \
         batch, spirl-<lambda step> (e.g. spirl-0.01)"
    )]
    UnknownStrategy { name: String },
    #[error("SPIRL lambda step must be a finite number > 0, got {value} in {name:?}")]
    LambdaStep { name: String, value: f64 },
    #[error(
        "w0_range = {value} is invalid: expected a number > 0 with 2a finite (w0 ~ U[-a, a]^d)"
    )]
    W0Range { value: f64 },
}

impl Strategy {
    /// Parse `random`, `r-cirl`, `p-cirl`, `anti-r`, `anti-p`, `omniscient`, `batch`, `spirl-<step>`.
    pub fn parse(name: &str) -> Result<Strategy, TeachError> {
        let s = match name {
            "random" => Strategy::Teacher(Teacher::Random),
            "r-cirl" => Strategy::Teacher(Teacher::Reward),
            "p-cirl" => Strategy::Teacher(Teacher::Probability),
            "anti-r" => Strategy::Teacher(Teacher::AntiReward),
            "anti-p" => Strategy::Teacher(Teacher::AntiProbability),
            "omniscient" => Strategy::Omniscient,
            "batch" => Strategy::Batch,
            _ => {
                let Some(step) = name.strip_prefix("spirl-") else {
                    return Err(TeachError::UnknownStrategy {
                        name: name.to_string(),
                    });
                };
                let value: f64 = step.parse().map_err(|_| TeachError::UnknownStrategy {
                    name: name.to_string(),
                })?;
                if !(value.is_finite() && value > 0.0) {
                    return Err(TeachError::LambdaStep {
                        name: name.to_string(),
                        value,
                    });
                }
                Strategy::SelfPaced { lambda_step: value }
            }
        };
        Ok(s)
    }

    /// The canonical name (inverse of [`Strategy::parse`]). SPIRL's lambda step prints as f64's
    /// `Display` in [1e-4, 1e16) (spirl-0.01, spirl-0.1, spirl-1, as always) and in exponent
    /// form outside it, where `Display` would write every zero (spirl-1e-300, not 300 zeros):
    /// the switch-over of f64's `Debug`.
    pub fn name(&self) -> String {
        match self {
            Strategy::Teacher(Teacher::Random) => "random".into(),
            Strategy::Teacher(Teacher::Reward) => "r-cirl".into(),
            Strategy::Teacher(Teacher::Probability) => "p-cirl".into(),
            Strategy::Teacher(Teacher::AntiReward) => "anti-r".into(),
            Strategy::Teacher(Teacher::AntiProbability) => "anti-p".into(),
            Strategy::Omniscient => "omniscient".into(),
            Strategy::Batch => "batch".into(),
            Strategy::SelfPaced { lambda_step } => {
                let debug = format!("{lambda_step:?}");
                if debug.contains('e') {
                    format!("spirl-{debug}")
                } else {
                    format!("spirl-{lambda_step}")
                }
            }
        }
    }

    /// The baseline a strategy is compared against: the random teacher for teachers, the batch
    /// learner for the learner's strategies.
    pub fn baseline(&self) -> Strategy {
        match self {
            Strategy::Teacher(_) | Strategy::Omniscient => Strategy::Teacher(Teacher::Random),
            Strategy::SelfPaced { .. } | Strategy::Batch => Strategy::Batch,
        }
    }
}

/// Relative difference below which two teacher scores are a tie.
pub const TIE_TOLERANCE: f64 = 1e-9;

impl Teacher {
    /// The order in which the pool is given (indices into `task.demos`). Ties keep pool order;
    /// scores within [`TIE_TOLERANCE`] (relative) of the first of a run count as tied, so that
    /// round-off in the scores (P-CIRL's come from a soft value iteration) cannot reorder
    /// demonstrations whose scores are equal in exact arithmetic.
    pub fn order(self, task: &Task, rng: &mut impl rand::Rng) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..task.n_demos()).collect();
        let by = |key: &[f64], idx: &mut Vec<usize>| {
            idx.sort_by(|&a, &b| key[b].total_cmp(&key[a]).then(a.cmp(&b)));
            let mut first = 0;
            while first < idx.len() {
                let top = key[idx[first]];
                let tol = TIE_TOLERANCE * (1.0 + top.abs());
                let end = (first..idx.len())
                    .find(|&i| top - key[idx[i]] > tol)
                    .unwrap_or(idx.len());
                idx[first..end].sort_unstable();
                first = end;
            }
        };
        match self {
            Teacher::Random => idx.shuffle(rng),
            Teacher::Reward => by(&task.demo_reward, &mut idx),
            Teacher::Probability => by(&task.demo_log_prob, &mut idx),
            Teacher::AntiReward => {
                by(&task.demo_reward, &mut idx);
                idx.reverse();
            }
            Teacher::AntiProbability => {
                by(&task.demo_log_prob, &mut idx);
                idx.reverse();
            }
        }
        idx
    }
}

/// The SPIRL loss -sum_t gamma^t log pi(a_t|s_t) of one demonstration, from `log_pi[s * A + a]`.
pub fn self_paced_loss(
    demo: &crate::mdp::Trajectory,
    log_pi: &[f64],
    n_actions: usize,
    gamma: f64,
) -> f64 {
    let mut g = 1.0;
    let mut loss = 0.0;
    for &(s, a) in &demo.steps {
        loss -= g * log_pi[s * n_actions + a];
        g *= gamma;
    }
    loss
}

/// Extra single steps [`grow_lambda`] takes after its jump of k steps (the jump's rounding
/// leaves it at most a step or two short whenever a step is resolvable at lambda's scale).
const LAMBDA_EXTRA_STEPS: usize = 64;

/// lambda after growing by whole update steps until `min_loss <= lambda`: lambda + k * step
/// for the smallest such k. When `step` is below f64's resolution at lambda's scale
/// (lambda + step == lambda; a step of 1e-300), whole steps cannot be counted in f64: the
/// exact lambda + k * step lies in [min_loss, min_loss + step) and rounds to `min_loss`,
/// which is returned. The loop is bounded by [`LAMBDA_EXTRA_STEPS`] either way. The result
/// is never below `min_loss` (every return is lambda >= `min_loss`, grown >= `min_loss` or
/// `min_loss` itself). A NaN `min_loss` comes back as NaN (the caller's error).
pub fn grow_lambda(lambda: f64, step: f64, min_loss: f64) -> f64 {
    if min_loss <= lambda {
        return lambda;
    }
    let k = ((min_loss - lambda) / step).ceil().max(1.0);
    let mut grown = lambda + k * step;
    for _ in 0..LAMBDA_EXTRA_STEPS {
        if grown >= min_loss {
            return grown;
        }
        let next = grown + step;
        if next == grown {
            break;
        }
        grown = next;
    }
    if grown >= min_loss { grown } else { min_loss }
}

/// w0 of seed index `i`: uniform in [-1, 1]^d from the stream "w0" ([`initial_weights_in`]
/// at the default [`DEFAULT_W0_RANGE`]).
pub fn initial_weights(seed: u64, i: usize, d: usize) -> Vec<f64> {
    initial_weights_in(seed, i, d, DEFAULT_W0_RANGE).expect("DEFAULT_W0_RANGE = 1 is a valid range")
}

/// The default half-width a of w0's range, 1 (the paper's U[-1, 1]^d).
pub const DEFAULT_W0_RANGE: f64 = 1.0;

/// w0 of seed index `i`: uniform in [-a, a]^d from the stream "w0", `a` = `w0_range` > 0
/// with 2a finite (the width of the range); [`initial_weights`] is a = 1.
pub fn initial_weights_in(
    seed: u64,
    i: usize,
    d: usize,
    w0_range: f64,
) -> Result<Vec<f64>, TeachError> {
    if !((2.0 * w0_range).is_finite() && w0_range > 0.0) {
        return Err(TeachError::W0Range { value: w0_range });
    }
    let mut rng = crate::seed::stream(seed, "w0", i as u64);
    Ok((0..d).map(|_| rng.gen_range(-w0_range..w0_range)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_fail() {
        for n in [
            "random",
            "r-cirl",
            "p-cirl",
            "anti-r",
            "anti-p",
            "omniscient",
            "batch",
            "spirl-0.01",
            "spirl-0.1",
            "spirl-1",
        ] {
            assert_eq!(Strategy::parse(n).unwrap().name(), n);
        }
        // Extreme lambda steps print compactly and still round-trip.
        for (n, want) in [
            ("spirl-1e-300", "spirl-1e-300"),
            ("spirl-0.000001", "spirl-1e-6"),
            ("spirl-2.5e-7", "spirl-2.5e-7"),
            ("spirl-1e20", "spirl-1e20"),
            ("spirl-0.0001", "spirl-0.0001"),
            ("spirl-100", "spirl-100"),
        ] {
            let s = Strategy::parse(n).unwrap();
            assert_eq!(s.name(), want);
            assert_eq!(Strategy::parse(want).unwrap(), s);
        }
        assert!(matches!(
            Strategy::parse("spirl--0.1"),
            Err(TeachError::LambdaStep { .. })
        ));
        assert!(matches!(
            Strategy::parse("greedy"),
            Err(TeachError::UnknownStrategy { .. })
        ));
    }

    #[test]
    fn lambda_grows_in_whole_steps() {
        assert_eq!(grow_lambda(0.5, 0.1, 0.3), 0.5);
        let l = grow_lambda(0.0, 0.01, 2.5);
        assert!((2.5..2.5 + 0.01 + 1e-12).contains(&l));
        // The jump of k steps and the single steps after it, as the loop always took them.
        for (lambda, step, min) in [(0.0f64, 0.01f64, 2.5f64), (1.0, 0.1, 1.05), (3.0, 0.3, 7.7)] {
            let k = ((min - lambda) / step).ceil().max(1.0);
            let mut want = lambda + k * step;
            while want < min {
                want += step;
            }
            assert_eq!(grow_lambda(lambda, step, min).to_bits(), want.to_bits());
        }
    }

    /// spirl-1e-300: a step lost in rounding (lambda + step == lambda) must not spin; lambda
    /// becomes the smallest loss, the rounding of lambda + k * step.
    #[test]
    fn lambda_step_lost_in_rounding_terminates() {
        for (lambda, min) in [
            (0.0, 2.5),
            (10.0, 10.5),
            (10.0, 10.000_000_000_000_002),
            (1e6, 3e7),
        ] {
            let l = grow_lambda(lambda, 1e-300, min);
            assert!(
                l >= min && l <= min * (1.0 + 4.0 * f64::EPSILON),
                "{lambda} -> {l} for {min}"
            );
        }
        assert_eq!(grow_lambda(10.0, 1e-300, 10.5), 10.5);
        // Steps at the edge of the resolution still land on or just past the smallest loss.
        let ulp = 10.0f64.next_up() - 10.0;
        for step in [ulp / 4.0, ulp / 2.0, ulp, 3.0 * ulp] {
            let l = grow_lambda(10.0, step, 10.0 + 1000.0 * ulp);
            assert!(
                l >= 10.0 + 1000.0 * ulp && l <= 10.0 + 1004.0 * ulp,
                "step {step}: {l}"
            );
        }
        assert!(grow_lambda(0.0, 1e-300, f64::NAN).is_nan());
        assert_eq!(grow_lambda(0.0, 1e-300, f64::INFINITY), f64::INFINITY);
    }
}
