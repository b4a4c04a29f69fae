//! The online MaxEnt IRL learner of the paper's Algorithm 1:
//! w_{t+1} = w_t + eta_t (mu_Xi_t - mu_pi_wt), eta_t = 1/t by default (t counted from 1).
//!
//! The learner's mu_pi_wt for a minibatch Xi_t is taken from that minibatch's own start states
//! with the demonstrations' horizon H (the caller computes it, exactly or by Monte-Carlo).
//! That makes the step the gradient of the minibatch's discounted log-likelihood
//! sum_t gamma^t log pi_w(a_t|s_t), up to a boundary term at t = H that is zero in expectation
//! when the demonstrations come from pi_w itself, so the step vanishes there.

use super::IrlError;
use super::soft_vi::{SoftSolver, SoftVi};
use crate::mdp::Mdp;

/// Step size schedule.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LearningRate {
    /// eta_t = 1 / t, t = 1, 2, ... (the paper's choice).
    #[default]
    InverseT,
    Constant(f64),
}

impl LearningRate {
    /// eta for the step with 1-based index `t`.
    pub fn eta(self, t: usize) -> f64 {
        match self {
            LearningRate::InverseT => 1.0 / t as f64,
            LearningRate::Constant(c) => c,
        }
    }
}

/// An online MaxEnt learner: reward weights and a warm-started soft value iteration.
#[derive(Debug, Clone)]
pub struct MaxEntLearner<'m> {
    solver: SoftSolver<'m>,
    w: Vec<f64>,
    steps: usize,
    rate: LearningRate,
}

impl<'m> MaxEntLearner<'m> {
    pub fn new(
        mdp: &'m Mdp,
        w0: Vec<f64>,
        soft_vi: SoftVi,
        rate: LearningRate,
    ) -> Result<Self, IrlError> {
        if w0.len() != mdp.n_features() {
            return Err(IrlError::WeightLength {
                expected: mdp.n_features(),
                got: w0.len(),
            });
        }
        if w0.iter().any(|x| !x.is_finite()) {
            return Err(IrlError::NotFinite {
                what: "initial weight",
            });
        }
        Ok(MaxEntLearner {
            solver: SoftSolver::new(mdp, soft_vi),
            w: w0,
            steps: 0,
            rate,
        })
    }

    pub fn weights(&self) -> &[f64] {
        &self.w
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Compute pi_wt by soft value iteration (warm-started from the previous solve).
    pub fn solve(&mut self) -> Result<&SoftSolver<'m>, IrlError> {
        self.solver.solve_weights(&self.w)?;
        Ok(&self.solver)
    }

    /// The solver of the last [`MaxEntLearner::solve`].
    pub fn solver(&self) -> &SoftSolver<'m> {
        &self.solver
    }

    /// One gradient step with the minibatch's mu_Xi and the learner's mu_pi from the same
    /// starts; returns the step size used.
    pub fn step(&mut self, mu_demos: &[f64], mu_learner: &[f64]) -> Result<f64, IrlError> {
        self.steps += 1;
        let eta = self.rate.eta(self.steps);
        for ((w, d), l) in self.w.iter_mut().zip(mu_demos).zip(mu_learner) {
            *w += eta * (d - l);
        }
        if self.w.iter().any(|x| !x.is_finite()) {
            return Err(IrlError::NotFinite {
                what: "learned weight",
            });
        }
        Ok(eta)
    }
}
