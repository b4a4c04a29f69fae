//! Learned policies rolled out in the simulator with the ball: after one step of learning with
//! the curriculum and with the anticurriculum teacher (the paper's video), and at the end of
//! training, from the start configurations of several demonstrations.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use ilirl_core::irl::{SoftVi, optimal_policy};
use ilirl_core::mdp::Mdp;
use ilirl_core::teach::Strategy;
use ilirl_robot::control::Component;
use ilirl_sim::SceneParams;
use ilirl_sim::rollout::{Rollout, RolloutParams, rollout};

use super::pipeline::RobotRun;

/// Start configurations used (the first samples of this many demonstrations, spread over the
/// pool).
pub const STARTS: usize = 4;

/// A policy to roll out: its name and reward weights.
#[derive(Debug, Clone)]
pub struct PolicySpec {
    /// e.g. `r-cirl@1` (after one step) or `r-cirl@final`.
    pub name: String,
    pub weights: Vec<f64>,
}

/// One rollout and where it started.
#[derive(Debug, Clone)]
pub struct PolicyRollout {
    pub policy: String,
    /// Demonstration (episode id) whose first configuration is the start.
    pub start_episode: u32,
    pub rollout: Rollout,
}

/// Every rollout of a run and what came of them.
#[derive(Debug, Clone)]
pub struct Rollouts {
    /// The policies rolled out ([`policies`]).
    pub specs: Vec<PolicySpec>,
    /// Every policy from every start, policy-major.
    pub rollouts: Vec<PolicyRollout>,
    /// Outcome counts per policy, in `specs` order.
    pub counts: Vec<RolloutCounts>,
    /// Wall-clock seconds of planning and rolling out.
    pub secs: f64,
}

/// Per-policy outcome counts.
#[derive(Debug, Clone, Serialize)]
pub struct RolloutCounts {
    pub policy: String,
    pub rollouts: usize,
    pub ball_in_cup: usize,
    pub ball_dropped: usize,
    pub reached_goal: usize,
    /// Mean number of moves (MDP steps) taken.
    pub mean_moves: f64,
}

/// The policies of the paper's video and the final ones, from seed 0's learners; plus the
/// teacher's own (w*) as a reference.
pub fn policies(run: &RobotRun) -> anyhow::Result<Vec<PolicySpec>> {
    let mut out = Vec::new();
    let seed0 = |name: &str| -> anyhow::Result<&ilirl_core::teach::History> {
        let s = Strategy::parse(name)?;
        run.result
            .runs_of(s)
            .and_then(|r| r.histories.first())
            .ok_or_else(|| anyhow::anyhow!("strategy {name} was not run"))
    };
    for name in ["r-cirl", "anti-r"] {
        let h = seed0(name)?;
        let w1 = h
            .weights
            .get(1)
            .ok_or_else(|| anyhow::anyhow!("{name}: the weights after one step were not kept"))?;
        out.push(PolicySpec {
            name: format!("{name}@1"),
            weights: w1.clone(),
        });
    }
    for name in ["r-cirl", "anti-r", "random", "batch"] {
        out.push(PolicySpec {
            name: format!("{name}@final"),
            weights: seed0(name)?.final_weights.clone(),
        });
    }
    out.push(PolicySpec {
        name: "teacher-w*".into(),
        weights: run.robot.task.true_weights.clone(),
    });
    Ok(out)
}

/// The robot's move in every state: the optimal (hard value iteration) policy of the reward
/// `w`, ties to the lowest index. The robot plans with the learned reward rather than
/// executing the MaxEnt policy itself: with one-hot features and ||w||_1 <= 1 the soft policy's
/// entropy bonus (about log of a state's degree per step) outweighs any reward difference, so
/// its most likely move heads for well-connected states instead of the goal, even under w*.
pub fn planned_moves(mdp: &Mdp, w: &[f64], soft_vi: SoftVi) -> anyhow::Result<Vec<usize>> {
    Ok(optimal_policy(mdp, &mdp.reward(w), soft_vi)?.action)
}

/// Roll every policy out from [`STARTS`] demonstration starts (in parallel; each rollout owns
/// its scene, so the result does not depend on the thread count).
pub fn roll_out(
    run: &RobotRun,
    specs: &[PolicySpec],
    scene: &SceneParams,
    params: &RolloutParams,
) -> anyhow::Result<Vec<PolicyRollout>> {
    let d = &run.discretisation;
    let components = Component::all_from(d);
    let soft_vi = run.result.experiment.soft_vi();
    let moves: Vec<Vec<usize>> = specs
        .iter()
        .map(|p| planned_moves(&run.robot.task.mdp, &p.weights, soft_vi))
        .collect::<anyhow::Result<_>>()?;
    let demos: Vec<&ilirl_robot::discretise::Episode> = run
        .robot
        .demo_episode_ids
        .iter()
        .filter_map(|id| run.episodes.iter().find(|e| e.id == *id))
        .collect();
    let n = STARTS.min(demos.len());
    let starts: Vec<(u32, [f64; 7])> = (0..n)
        .filter_map(|k| {
            let e = demos[k * demos.len() / n.max(1)];
            e.states.first().map(|q| (e.id, *q))
        })
        .collect();
    let jobs: Vec<(usize, usize)> = (0..specs.len())
        .flat_map(|p| (0..starts.len()).map(move |s| (p, s)))
        .collect();
    let assign = |q: &[f64; 7]| d.assign(q);
    jobs.par_iter()
        .map(|&(p, s)| {
            let table = &moves[p];
            let mut policy = |state: usize| table[state];
            let (id, q0) = starts[s];
            let r = rollout(scene, &components, &assign, &mut policy, d.goal, q0, params)?;
            Ok(PolicyRollout {
                policy: specs[p].name.clone(),
                start_episode: id,
                rollout: r,
            })
        })
        .collect()
}

/// Outcome counts per policy, in `specs` order.
pub fn counts(specs: &[PolicySpec], rollouts: &[PolicyRollout]) -> Vec<RolloutCounts> {
    specs
        .iter()
        .map(|p| {
            let mine: Vec<&Rollout> = rollouts
                .iter()
                .filter(|r| r.policy == p.name)
                .map(|r| &r.rollout)
                .collect();
            RolloutCounts {
                policy: p.name.clone(),
                rollouts: mine.len(),
                ball_in_cup: mine.iter().filter(|r| r.ball_in_cup).count(),
                ball_dropped: mine.iter().filter(|r| r.ball_dropped).count(),
                reached_goal: mine.iter().filter(|r| r.reached_goal).count(),
                mean_moves: mine.iter().map(|r| r.moves as f64).sum::<f64>()
                    / mine.len().max(1) as f64,
            }
        })
        .collect()
}

/// The rollouts stage of the robot experiment: plan with seed 0's learned rewards
/// ([`policies`]), roll every policy out from the demonstration starts ([`roll_out`], on the
/// current rayon pool) and count the outcomes ([`counts`]).
pub fn run(
    run: &RobotRun,
    scene: &SceneParams,
    params: &RolloutParams,
) -> anyhow::Result<Rollouts> {
    let t = Instant::now();
    let specs = policies(run)?;
    let rollouts = roll_out(run, &specs, scene, params)?;
    let counts = counts(&specs, &rollouts);
    Ok(Rollouts {
        specs,
        rollouts,
        counts,
        secs: t.elapsed().as_secs_f64(),
    })
}
