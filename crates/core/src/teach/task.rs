//! A teaching task: an environment with its true reward, the expert's optimal policy, and the
//! pool of expert demonstrations the teacher orders (or the self-paced learner picks from).

use rand::Rng;

use crate::irl::occupancy::{Horizon, trajectory_features, try_feature_expectation};
use crate::irl::sample::sample_trajectory;
use crate::irl::{DeterministicPolicy, IrlError, SoftSolver, SoftVi, SoftViParams, optimal_policy};
use crate::mdp::{Mdp, Trajectory};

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
    /// The expert's optimal (hard) policy under w*.
    pub expert: DeterministicPolicy,
    /// mu_pi* of the optimal policy from the MDP's start distribution (the demonstrations'
    /// starts) over the horizon: the target of both error metrics.
    pub expert_features: Vec<f64>,
    /// sum_t log pi_w*(a_t|s_t) of each demonstration under the soft policy of w* (P-CIRL).
    pub demo_log_prob: Vec<f64>,
    /// <w*, mu_xi> of each demonstration (R-CIRL).
    pub demo_reward: Vec<f64>,
}

/// Value error bound of the teacher's soft policy pi_w* (P-CIRL's scores).
const TEACHER_TOL: f64 = 1e-11;

impl Task {
    /// Build a task: the expert's optimal policy by hard value iteration, one demonstration of
    /// `horizon` steps from each of `starts`, with a fraction `random_action_prob` of random
    /// actions (suboptimal demonstrations), sampled with `rng`.
    pub fn new(
        mdp: Mdp,
        true_weights: Vec<f64>,
        starts: &[usize],
        horizon: usize,
        random_action_prob: f64,
        soft_vi: SoftVi,
        rng: &mut impl Rng,
    ) -> Result<Task, IrlError> {
        let reward = mdp.reward(&true_weights);
        let expert = optimal_policy(&mdp, &reward, soft_vi)?;
        let table = expert.to_table(mdp.n_actions());
        let demos: Vec<Trajectory> = starts
            .iter()
            .map(|&s| sample_trajectory(&mdp, &table, s, horizon, random_action_prob, rng))
            .collect();
        let expert_features =
            try_feature_expectation(&mdp, &table, mdp.start(), Horizon::Finite(horizon))?;
        Self::assemble(
            mdp,
            (true_weights, reward),
            horizon,
            demos,
            expert,
            Some(expert_features),
            soft_vi,
        )
    }

    /// A task whose demonstrations were recorded rather than sampled (the robot): the expert's
    /// feature expectation is then the demonstrations' mean mu_Xi, which is what the paper's
    /// robot experiment measures the learner against, and the MDP's start distribution should
    /// be the demonstrations' start states. `expert` is still the hard-optimal policy under w*
    /// (for reference and the omniscient teacher). Demonstrations must be non-empty.
    pub fn from_demonstrations(
        mdp: Mdp,
        true_weights: Vec<f64>,
        demos: Vec<Trajectory>,
        soft_vi: SoftVi,
    ) -> Result<Task, IrlError> {
        let reward = mdp.reward(&true_weights);
        let expert = optimal_policy(&mdp, &reward, soft_vi)?;
        let horizon = demos.iter().map(Trajectory::len).max().unwrap_or(0);
        Self::assemble(
            mdp,
            (true_weights, reward),
            horizon,
            demos,
            expert,
            None,
            soft_vi,
        )
    }

    /// The per-demonstration quantities the teachers need; `weights` is w* with its reward
    /// table, `expert_features` defaults to the demonstrations' mean.
    fn assemble(
        mdp: Mdp,
        weights: (Vec<f64>, Vec<f64>),
        horizon: usize,
        demos: Vec<Trajectory>,
        expert: DeterministicPolicy,
        expert_features: Option<Vec<f64>>,
        soft_vi: SoftVi,
    ) -> Result<Task, IrlError> {
        let (true_weights, reward) = weights;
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
        // The teacher's pi_w* to near machine precision, so that demonstrations with equal
        // probabilities get equal scores (up to round-off) and the teachers' tie rule applies.
        let teacher_vi = SoftViParams {
            tol: soft_vi.tol().min(TEACHER_TOL),
            ..SoftViParams::default()
        }
        .check()?;
        let mut solver = SoftSolver::new(&mdp, teacher_vi);
        solver.solve(&reward)?;
        let log_pi = solver.log_policy();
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
            expert_features,
            demo_log_prob,
            demo_reward,
        })
    }

    pub fn n_demos(&self) -> usize {
        self.demos.len()
    }
}
