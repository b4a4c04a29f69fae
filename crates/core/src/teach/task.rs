//! A teaching task: an environment with its true reward, the expert's optimal policy, and the
//! pool of expert demonstrations the teacher orders (or the self-paced learner picks from).
//!
//! Who demonstrates is a choice ([`Expert`], default [`Expert::Hard`]): the hard-optimal
//! policy under w*, or the soft policy pi_w* of w*; the error metrics' target mu_pi* is the
//! feature expectation of the same policy.

use rand::Rng;

use crate::irl::occupancy::{Horizon, trajectory_features, try_feature_expectation};
use crate::irl::sample::sample_trajectory;
use crate::irl::{DeterministicPolicy, IrlError, SoftSolver, SoftVi, SoftViParams, optimal_policy};
use crate::mdp::{Mdp, Trajectory};

/// The policy that gives the demonstrations, and whose feature expectation the error metrics
/// are measured against. The default is [`Expert::Hard`] (the paper's optimal expert).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, PartialOrd, Ord, Hash)]
pub enum Expert {
    /// The hard-optimal policy under w* (hard value iteration, ties to the lowest action):
    /// demonstrations follow it and mu_pi* is its feature expectation.
    #[default]
    Hard,
    /// The soft policy pi_w* of w* (soft value iteration to the teacher's precision, the policy
    /// P-CIRL scores with): demonstrations are sampled from it and mu_pi* is its exact feature
    /// expectation, so a learner at w* has zero expected error.
    Soft,
}

impl Expert {
    pub const ALL: [Expert; 2] = [Expert::Hard, Expert::Soft];

    pub fn name(self) -> &'static str {
        match self {
            Expert::Hard => "hard",
            Expert::Soft => "soft",
        }
    }

    /// Parse `hard` or `soft` (the inverse of [`Expert::name`]).
    pub fn parse(name: &str) -> Option<Expert> {
        Expert::ALL.into_iter().find(|e| e.name() == name)
    }
}

/// How [`Task::sample`] draws the pool: one demonstration of `horizon` steps from each of
/// `starts` (repeats allowed), by `expert`, with a fraction `random_action_prob` of random
/// actions (suboptimal demonstrations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoPlan<'a> {
    pub starts: &'a [usize],
    pub horizon: usize,
    pub random_action_prob: f64,
    pub expert: Expert,
}

/// An MDP with a true reward and the expert's pool of demonstrations.
#[derive(Debug, Clone)]
pub struct Task {
    pub mdp: Mdp,
    pub true_weights: Vec<f64>,
    /// Length of every demonstration; also the horizon of the learner's feature expectations.
    pub horizon: usize,
    pub demos: Vec<Trajectory>,
    /// mu_xi of each demonstration.
    pub demo_features: Vec<Vec<f64>>,
    /// The optimal (hard) policy under w* (the demonstrator itself unless `demonstrator` is
    /// [`Expert::Soft`]).
    pub expert: DeterministicPolicy,
    /// Which policy sampled the demonstrations ([`Expert::Hard`] for recorded ones).
    pub demonstrator: Expert,
    /// mu_pi* of the demonstrator's policy from the MDP's start distribution (the
    /// demonstrations' starts) over the horizon: the target of both error metrics.
    pub expert_features: Vec<f64>,
    /// sum_t log pi_w*(a_t|s_t) of each demonstration under the soft policy of w* (P-CIRL).
    pub demo_log_prob: Vec<f64>,
    /// <w*, mu_xi> of each demonstration (R-CIRL).
    pub demo_reward: Vec<f64>,
}

/// Value error bound of the teacher's soft policy pi_w* (P-CIRL's scores).
const TEACHER_TOL: f64 = 1e-11;

impl Task {
    /// Build a task: the expert's optimal policy by hard value iteration, and the pool `plan`
    /// samples with `rng` (see [`DemoPlan`]). The error metrics' target is the feature
    /// expectation of `plan.expert`'s policy from the MDP's start distribution over
    /// `plan.horizon`.
    pub fn sample(
        mdp: Mdp,
        true_weights: Vec<f64>,
        plan: DemoPlan<'_>,
        soft_vi: SoftVi,
        rng: &mut impl Rng,
    ) -> Result<Task, IrlError> {
        let horizon = plan.horizon;
        let reward = mdp.reward(&true_weights);
        let expert = optimal_policy(&mdp, &reward, soft_vi)?;
        let log_pi = teacher_log_policy(&mdp, &reward, soft_vi)?;
        let table = match plan.expert {
            Expert::Hard => expert.to_table(mdp.n_actions()),
            // pi_w* = exp(log pi_w*), exactly zero on unavailable actions (log = -inf).
            Expert::Soft => log_pi.iter().map(|l| l.exp()).collect(),
        };
        let demos: Vec<Trajectory> = plan
            .starts
            .iter()
            .map(|&s| sample_trajectory(&mdp, &table, s, horizon, plan.random_action_prob, rng))
            .collect();
        let expert_features =
            try_feature_expectation(&mdp, &table, mdp.start(), Horizon::Finite(horizon))?;
        Self::assemble(
            mdp,
            true_weights,
            horizon,
            demos,
            (expert, plan.expert),
            Some(expert_features),
            log_pi,
        )
    }

    /// A task whose demonstrations were recorded rather than sampled (the robot): the expert's
    /// feature expectation is then the demonstrations' mean mu_Xi, which is what the paper's
    /// robot experiment measures the learner against, and the MDP's start distribution should
    /// be the demonstrations' start states. `expert` is still the hard-optimal policy under w*
    /// (for reference and the omniscient teacher). The pool must hold at least one
    /// demonstration, each of at least one step, every step an available (state, action) of
    /// the MDP; anything else is an error.
    pub fn from_demonstrations(
        mdp: Mdp,
        true_weights: Vec<f64>,
        demos: Vec<Trajectory>,
        soft_vi: SoftVi,
    ) -> Result<Task, IrlError> {
        check_demonstrations(&mdp, &demos)?;
        let reward = mdp.reward(&true_weights);
        let expert = optimal_policy(&mdp, &reward, soft_vi)?;
        let log_pi = teacher_log_policy(&mdp, &reward, soft_vi)?;
        let horizon = demos.iter().map(Trajectory::len).max().unwrap_or(0);
        Self::assemble(
            mdp,
            true_weights,
            horizon,
            demos,
            (expert, Expert::Hard),
            None,
            log_pi,
        )
    }

    /// The per-demonstration quantities the teachers need; `experts` is the hard-optimal
    /// policy and the demonstrator, `expert_features` defaults to the demonstrations' mean,
    /// `log_pi` is the teacher's log pi_w* ([`teacher_log_policy`]).
    fn assemble(
        mdp: Mdp,
        true_weights: Vec<f64>,
        horizon: usize,
        demos: Vec<Trajectory>,
        experts: (DeterministicPolicy, Expert),
        expert_features: Option<Vec<f64>>,
        log_pi: Vec<f64>,
    ) -> Result<Task, IrlError> {
        let (expert, demonstrator) = experts;
        let demo_features: Vec<Vec<f64>> =
            demos.iter().map(|d| trajectory_features(&mdp, d)).collect();
        let expert_features = expert_features.unwrap_or_else(|| {
            let mut mean = vec![0.0; mdp.n_features()];
            for mu in &demo_features {
                for (e, x) in mean.iter_mut().zip(mu) {
                    *e += x / demo_features.len().max(1) as f64;
                }
            }
            mean
        });
        let n_a = mdp.n_actions();
        let demo_log_prob = demos
            .iter()
            .map(|d| d.steps.iter().map(|&(s, a)| log_pi[s * n_a + a]).sum())
            .collect();
        let demo_reward = demo_features
            .iter()
            .map(|mu| mu.iter().zip(&true_weights).map(|(x, w)| x * w).sum())
            .collect();
        Ok(Task {
            mdp,
            true_weights,
            horizon,
            demos,
            demo_features,
            expert,
            demonstrator,
            expert_features,
            demo_log_prob,
            demo_reward,
        })
    }

    pub fn n_demos(&self) -> usize {
        self.demos.len()
    }
}

/// Recorded demonstrations a task can use: at least one, each non-empty, every (state, action)
/// in range and available in `mdp` (the first offending one is the error).
fn check_demonstrations(mdp: &Mdp, demos: &[Trajectory]) -> Result<(), IrlError> {
    if demos.is_empty() {
        return Err(IrlError::NoDemonstrations);
    }
    for (index, demo) in demos.iter().enumerate() {
        if demo.steps.is_empty() {
            return Err(IrlError::EmptyDemonstration { index });
        }
        for (step, &(state, action)) in demo.steps.iter().enumerate() {
            if state >= mdp.n_states() {
                return Err(IrlError::DemonstrationState {
                    index,
                    step,
                    state,
                    n_states: mdp.n_states(),
                });
            }
            if action >= mdp.n_actions() || !mdp.is_available(state, action) {
                return Err(IrlError::DemonstrationAction {
                    index,
                    step,
                    state,
                    action,
                    n_actions: mdp.n_actions(),
                });
            }
        }
    }
    Ok(())
}

/// log pi_w*(a|s) `[S * A]` of the teacher's soft policy, to near machine precision, so that
/// demonstrations with equal probabilities get equal scores (up to round-off) and the
/// teachers' tie rule applies; `reward` is w*'s table.
fn teacher_log_policy(mdp: &Mdp, reward: &[f64], soft_vi: SoftVi) -> Result<Vec<f64>, IrlError> {
    let teacher_vi = SoftViParams {
        tol: soft_vi.tol().min(TEACHER_TOL),
        ..SoftViParams::default()
    }
    .check()?;
    let mut solver = SoftSolver::new(mdp, teacher_vi);
    solver.solve(reward)?;
    Ok(solver.log_policy())
}
