//! The online MaxEnt IRL learner of the paper's Algorithm 1:
//! w_{t+1} = w_t + eta_t (mu_Xi_t - mu_pi_wt), eta_t = 1/t by default (t counted from 1).
//!
//! The learner's mu_pi_wt for a minibatch Xi_t is taken from that minibatch's own start states
//! with the demonstrations' horizon H (the caller computes it, exactly or by Monte-Carlo).
//! That makes the step the gradient of the minibatch's discounted log-likelihood
//! sum_t gamma^t log pi_w(a_t|s_t), up to a boundary term at t = H that is zero in expectation
//! when the demonstrations come from pi_w itself, so the step vanishes there.
//!
//! The step is gradient *ascent* on g_t = mu_Xi_t - mu_pi_wt (the log-likelihood's gradient),
//! with one of the [`Optimizer`]s: the paper's SGD with eta_t = c / t (c = 1, the default), a
//! constant step, AdaGrad or Adam. The learner keeps the optimizer's state;
//! [`MaxEntLearner::preview`] gives the next step's w_{t+1} without taking it (the omniscient
//! teacher's prediction).

use super::IrlError;
use super::soft_vi::{SoftSolver, SoftVi};
use crate::mdp::Mdp;

/// How the learner turns the gradient g_t = mu_Xi_t - mu_pi_wt into a step (ascent; t is the
/// 1-based index of the step). The default is the paper's [`Optimizer::InverseT`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Optimizer {
    /// SGD with eta_t = 1 / t, t = 1, 2, ... (the paper's choice; [`Optimizer::Sgd`] with
    /// c = 1, bit for bit).
    #[default]
    InverseT,
    /// SGD with eta_t = c / t; c finite and > 0.
    Sgd { c: f64 },
    /// SGD with a constant eta_t = the value, finite.
    Constant(f64),
    /// AdaGrad: G_t = G_{t-1} + g_t^2 (per coordinate, G_0 = 0),
    /// w_{t+1} = w_t + eta g_t / (sqrt(G_t) + eps); eta and eps finite and > 0
    /// ([`Optimizer::adagrad`]: eps = 1e-8).
    AdaGrad { eta: f64, eps: f64 },
    /// Adam with bias correction: m_t = beta1 m_{t-1} + (1 - beta1) g_t,
    /// v_t = beta2 v_{t-1} + (1 - beta2) g_t^2 (m_0 = v_0 = 0),
    /// w_{t+1} = w_t + eta m^_t / (sqrt(v^_t) + eps) with m^_t = m_t / (1 - beta1^t),
    /// v^_t = v_t / (1 - beta2^t). eta, eps finite and > 0, beta1 and beta2 in [0, 1)
    /// ([`Optimizer::adam`]: beta1 = 0.9, beta2 = 0.999, eps = 1e-8).
    Adam {
        eta: f64,
        beta1: f64,
        beta2: f64,
        eps: f64,
    },
}

/// AdaGrad's and Adam's default eps.
pub const DEFAULT_EPS: f64 = 1e-8;

impl Optimizer {
    /// AdaGrad with step `eta` and eps = [`DEFAULT_EPS`].
    pub fn adagrad(eta: f64) -> Optimizer {
        Optimizer::AdaGrad {
            eta,
            eps: DEFAULT_EPS,
        }
    }

    /// Adam with step `eta`, beta1 = 0.9, beta2 = 0.999, eps = [`DEFAULT_EPS`].
    pub fn adam(eta: f64) -> Optimizer {
        Optimizer::Adam {
            eta,
            beta1: 0.9,
            beta2: 0.999,
            eps: DEFAULT_EPS,
        }
    }

    /// The optimizer, or an error naming the first field with an impossible value.
    pub fn check(self) -> Result<Optimizer, IrlError> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(IrlError::Parameter {
                    name,
                    value,
                    expected: "a finite number > 0",
                })
            }
        };
        let decay = |name: &'static str, value: f64| {
            if (0.0..1.0).contains(&value) {
                Ok(())
            } else {
                Err(IrlError::Parameter {
                    name,
                    value,
                    expected: "a number in [0, 1)",
                })
            }
        };
        match self {
            Optimizer::InverseT => {}
            Optimizer::Constant(eta) if !eta.is_finite() => {
                return Err(IrlError::Parameter {
                    name: "constant eta",
                    value: eta,
                    expected: "a finite number",
                });
            }
            Optimizer::Constant(_) => {}
            Optimizer::Sgd { c } => positive("sgd c", c)?,
            Optimizer::AdaGrad { eta, eps } => {
                positive("adagrad eta", eta)?;
                positive("adagrad eps", eps)?;
            }
            Optimizer::Adam {
                eta,
                beta1,
                beta2,
                eps,
            } => {
                positive("adam eta", eta)?;
                decay("adam beta1", beta1)?;
                decay("adam beta2", beta2)?;
                positive("adam eps", eps)?;
            }
        }
        Ok(self)
    }

    /// eta for the step with 1-based index `t`: c / t or the constant for SGD, the base step
    /// eta for AdaGrad and Adam (whose per-coordinate steps also depend on their state).
    pub fn eta(self, t: usize) -> f64 {
        match self {
            Optimizer::InverseT => 1.0 / t as f64,
            Optimizer::Sgd { c } => c / t as f64,
            Optimizer::Constant(c) => c,
            Optimizer::AdaGrad { eta, .. } | Optimizer::Adam { eta, .. } => eta,
        }
    }
}

/// The state an [`Optimizer`] carries between steps: AdaGrad's sum of squared gradients,
/// Adam's moments (empty for SGD).
#[derive(Debug, Clone, Default, PartialEq)]
struct OptimizerState {
    /// AdaGrad's G, or Adam's m.
    first: Vec<f64>,
    /// Adam's v.
    second: Vec<f64>,
}

impl OptimizerState {
    fn new(optimizer: Optimizer, d: usize) -> OptimizerState {
        match optimizer {
            Optimizer::InverseT | Optimizer::Sgd { .. } | Optimizer::Constant(_) => {
                OptimizerState::default()
            }
            Optimizer::AdaGrad { .. } => OptimizerState {
                first: vec![0.0; d],
                second: Vec::new(),
            },
            Optimizer::Adam { .. } => OptimizerState {
                first: vec![0.0; d],
                second: vec![0.0; d],
            },
        }
    }

    /// Step `t` (1-based) of `optimizer` on `grad` from `w`, in place: w_{t+1} and the state
    /// after it.
    fn apply(&mut self, optimizer: Optimizer, t: usize, w: &mut [f64], grad: &[f64]) {
        match optimizer {
            Optimizer::InverseT | Optimizer::Sgd { .. } | Optimizer::Constant(_) => {
                let eta = optimizer.eta(t);
                for (w, g) in w.iter_mut().zip(grad) {
                    *w += eta * g;
                }
            }
            Optimizer::AdaGrad { eta, eps } => {
                for ((w, g), sum) in w.iter_mut().zip(grad).zip(&mut self.first) {
                    *sum += g * g;
                    *w += eta * g / (sum.sqrt() + eps);
                }
            }
            Optimizer::Adam {
                eta,
                beta1,
                beta2,
                eps,
            } => {
                let t = t as f64;
                let (c1, c2) = (1.0 - beta1.powf(t), 1.0 - beta2.powf(t));
                let moments = self.first.iter_mut().zip(&mut self.second);
                for ((w, g), (m, v)) in w.iter_mut().zip(grad).zip(moments) {
                    *m = beta1 * *m + (1.0 - beta1) * g;
                    *v = beta2 * *v + (1.0 - beta2) * g * g;
                    *w += eta * (*m / c1) / ((*v / c2).sqrt() + eps);
                }
            }
        }
    }
}

/// An online MaxEnt learner: reward weights, a warm-started soft value iteration and the
/// optimizer's state.
#[derive(Debug, Clone)]
pub struct MaxEntLearner<'m> {
    solver: SoftSolver<'m>,
    w: Vec<f64>,
    steps: usize,
    rate: Optimizer,
    state: OptimizerState,
}

impl<'m> MaxEntLearner<'m> {
    /// A learner at `w0`; the optimizer is checked ([`Optimizer::check`]).
    pub fn new(
        mdp: &'m Mdp,
        w0: Vec<f64>,
        soft_vi: SoftVi,
        rate: Optimizer,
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
        let rate = rate.check()?;
        Ok(MaxEntLearner {
            solver: SoftSolver::new(mdp, soft_vi),
            state: OptimizerState::new(rate, w0.len()),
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

    /// One ascent step on the gradient `grad` (`[d]`) with the optimizer, updating its state;
    /// returns eta of the step ([`Optimizer::eta`]).
    pub fn step_gradient(&mut self, grad: &[f64]) -> Result<f64, IrlError> {
        self.check_gradient(grad)?;
        self.steps += 1;
        self.state.apply(self.rate, self.steps, &mut self.w, grad);
        if self.w.iter().any(|x| !x.is_finite()) {
            return Err(IrlError::NotFinite {
                what: "learned weight",
            });
        }
        Ok(self.rate.eta(self.steps))
    }

    /// w_{t+1} that [`MaxEntLearner::step_gradient`] would reach on `grad`, without changing
    /// the weights, the step count or the optimizer's state (the same bits as the step).
    pub fn preview(&self, grad: &[f64]) -> Vec<f64> {
        let mut w = self.w.clone();
        let mut state = self.state.clone();
        state.apply(self.rate, self.steps + 1, &mut w, grad);
        w
    }

    fn check_gradient(&self, grad: &[f64]) -> Result<(), IrlError> {
        if grad.len() != self.w.len() {
            return Err(IrlError::WeightLength {
                expected: self.w.len(),
                got: grad.len(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgd_with_c_one_is_inverse_t_bit_for_bit() {
        for t in 1..1000 {
            assert_eq!(
                Optimizer::InverseT.eta(t).to_bits(),
                Optimizer::Sgd { c: 1.0 }.eta(t).to_bits()
            );
        }
    }

    #[test]
    fn impossible_optimizer_values_name_their_field() {
        let cases = [
            (Optimizer::adam(0.0), "adam eta"),
            (Optimizer::adam(-1.0), "adam eta"),
            (
                Optimizer::Adam {
                    eta: 0.1,
                    beta1: 1.0,
                    beta2: 0.999,
                    eps: 1e-8,
                },
                "adam beta1",
            ),
            (
                Optimizer::Adam {
                    eta: 0.1,
                    beta1: 0.9,
                    beta2: -0.1,
                    eps: 1e-8,
                },
                "adam beta2",
            ),
            (
                Optimizer::Adam {
                    eta: 0.1,
                    beta1: 0.9,
                    beta2: 0.999,
                    eps: 0.0,
                },
                "adam eps",
            ),
            (Optimizer::adagrad(f64::NAN), "adagrad eta"),
            (
                Optimizer::AdaGrad {
                    eta: 0.1,
                    eps: -1.0,
                },
                "adagrad eps",
            ),
            (Optimizer::Sgd { c: 0.0 }, "sgd c"),
        ];
        for (o, field) in cases {
            match o.check() {
                Err(IrlError::Parameter { name, .. }) => assert_eq!(name, field, "{o:?}"),
                other => panic!("{o:?}: {other:?}"),
            }
        }
        assert!(Optimizer::adam(0.1).check().is_ok());
        assert!(Optimizer::adagrad(0.1).check().is_ok());
    }
}
