//! The robot task (Appendix C), built from the GMM and the demonstrations: the robot's MDP (one
//! state per mixture component, action j = "move to state j", available only towards adjacent
//! states (deterministic), one-hot state features, the teacher's reward from the overlap
//! towards the goal) and the demonstrations as state sequences.

use anyhow::{Context, bail};
use ndarray::Array3;

use ilirl_core::irl::SoftVi;
use ilirl_core::mdp::{MdpBuilder, Trajectory};
use ilirl_core::teach::Task;
use ilirl_robot::discretise::Discretisation;

/// Discount of the robot MDP, as in the gridworlds.
pub const GAMMA: f64 = 0.9;

/// The teaching task of the robot, plus which recorded episode each demonstration came from.
#[derive(Debug, Clone)]
pub struct RobotTask {
    pub task: Task,
    /// Episode id of each demonstration in `task.demos`.
    pub demo_episode_ids: Vec<u32>,
    /// Number of adjacent (unordered, distinct) state pairs.
    pub adjacent_pairs: usize,
}

/// `(s_0, s_1), (s_1, s_2), ...` then staying at the last state up to `horizon` steps: a
/// demonstration ends where the demonstrator stopped (after tipping, at the goal), and the
/// learner's finite-horizon feature expectation is measured over the same number of steps.
/// An empty sequence gives an empty trajectory.
pub fn trajectory_from_sequence(states: &[usize], horizon: usize) -> Trajectory {
    let Some(last) = states.len().checked_sub(1) else {
        return Trajectory::default();
    };
    let steps = (0..horizon)
        .map(|t| (states[t.min(last)], states[(t + 1).min(last)]))
        .collect();
    Trajectory { steps }
}

/// Build the robot task from a discretisation and the demonstrations' state sequences
/// (`(episode id, sequence)`); the start distribution is that of the demonstrations' first
/// states, the horizon the longest sequence.
pub fn robot_task(
    d: &Discretisation,
    demos: &[(u32, Vec<usize>)],
    soft_vi: SoftVi,
) -> anyhow::Result<RobotTask> {
    let n = d.n_states();
    if demos.is_empty() {
        bail!("no demonstrations to teach with");
    }
    if let Some((id, _)) = demos.iter().find(|(_, s)| s.is_empty()) {
        bail!("demonstration {id} has no samples");
    }
    let mut transitions = Vec::new();
    let mut adjacent_pairs = 0;
    for s in 0..n {
        for j in 0..n {
            if d.adjacent[s][j] {
                transitions.push((s, j, j, 1.0));
                if j > s {
                    adjacent_pairs += 1;
                }
            }
        }
    }
    let features = Array3::from_shape_fn((n, n, n), |(s, _, k)| if s == k { 1.0 } else { 0.0 });
    let mut start = vec![0.0; n];
    for (_, seq) in demos {
        start[seq[0]] += 1.0 / demos.len() as f64;
    }
    let mdp = MdpBuilder {
        n_states: n,
        n_actions: n,
        gamma: GAMMA,
        features,
        transitions,
        start,
    }
    .build()
    .context("building the robot MDP")?;
    let horizon = demos.iter().map(|(_, s)| s.len()).max().unwrap_or(1).max(2);
    let trajectories: Vec<Trajectory> = demos
        .iter()
        .map(|(_, s)| trajectory_from_sequence(s, horizon))
        .collect();
    for (t, (id, _)) in trajectories.iter().zip(demos) {
        for &(s, a) in &t.steps {
            if !mdp.is_available(s, a) {
                bail!("demonstration {id} moves from state {s} to the non-adjacent state {a}");
            }
        }
    }
    let task = Task::from_demonstrations(mdp, d.reward.clone(), trajectories, soft_vi)
        .context("building the robot task")?;
    Ok(RobotTask {
        task,
        demo_episode_ids: demos.iter().map(|(id, _)| *id).collect(),
        adjacent_pairs,
    })
}
