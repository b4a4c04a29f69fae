//! The paper's mathematics of learning a reward: soft value iteration, occupancy and feature
//! expectations (exact and Monte-Carlo), trajectory sampling, the online MaxEnt learner and the
//! error metrics.
//!
//! Pure: no I/O, no clock, no logging. Uses `mdp`; must not import `teach` or anything above.

pub mod band;
pub mod fastmath;
pub mod hard_vi;
pub mod learner;
pub mod metrics;
pub mod occupancy;
pub mod sample;
pub mod simd;
pub mod soft_vi;
pub mod transitions;

pub use learner::{MaxEntLearner, Optimizer};
pub use occupancy::Horizon;
pub use soft_vi::{
    DeterministicPolicy, SoftMethod, SoftSolver, SoftVi, SoftViParams, optimal_policy,
};

/// Why a learning computation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IrlError {
    #[error("{name} = {value} is invalid: expected {expected}")]
    Parameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(
        "value iteration did not converge in {iterations} iterations (residual {residual:e} > {tol:e}); \
         raise max_iter or tol"
    )]
    NotConverged {
        iterations: usize,
        residual: f64,
        tol: f64,
    },
    #[error("{what} is not finite (weights too large?)")]
    NotFinite { what: &'static str },
    /// A result (or the reward it came from) left the range of f64: an infinite or NaN
    /// value, policy, reward or feature expectation is an error, never an answer.
    #[error(
        "{quantity} at index {index} is {value}, not a finite number: the weights or features \
         are too large for f64; scale them down"
    )]
    NonFiniteResult {
        /// What overflowed, and how it is indexed (e.g. "soft value V(s), index s").
        quantity: &'static str,
        index: usize,
        value: f64,
    },
    #[error("reward table has {got} entries, expected S * A = {expected}")]
    RewardLength { expected: usize, got: usize },
    #[error("weight vector has {got} entries, the MDP has {expected} features")]
    WeightLength { expected: usize, got: usize },
    #[error("the pool of demonstrations is empty: a task needs at least one")]
    NoDemonstrations,
    #[error("demonstration {index} has no steps: each needs at least one (state, action) pair")]
    EmptyDemonstration { index: usize },
    #[error(
        "demonstration {index}, step {step}: state {state} is out of range (the MDP has \
         {n_states} states)"
    )]
    DemonstrationState {
        index: usize,
        step: usize,
        state: usize,
        n_states: usize,
    },
    #[error(
        "demonstration {index}, step {step}: action {action} is not available in state {state} \
         (the MDP has {n_actions} actions; an action is available where it has transitions)"
    )]
    DemonstrationAction {
        index: usize,
        step: usize,
        state: usize,
        action: usize,
        n_actions: usize,
    },
}
