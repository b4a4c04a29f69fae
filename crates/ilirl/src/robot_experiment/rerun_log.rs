//! A robot run to a Rerun recording: the scene, the state space seen from the tray, the
//! rollouts of the curriculum and anticurriculum learners side by side, Figure 7's expected
//! reward, and the experiment's curves and curricula (through `experiment::rerun_log`).

use std::path::Path;

use ilirl_record::Recorder;
use ilirl_record::log::blueprint_with;
use ilirl_record::robot as record_robot;

use crate::experiment::rerun_log as experiment_log;

use super::pipeline::RobotRun;
use super::rollouts::PolicyRollout;
use super::summary::expected_reward;

/// Tab label of the robot experiment.
pub const LABEL: &str = "Robot (Panda, GMM states)";

/// What goes into a robot run's recording.
#[derive(Clone, Copy)]
pub struct RunRecording<'a> {
    pub run: &'a RobotRun,
    /// Every rollout ([`super::rollouts::Rollouts::rollouts`]).
    pub rollouts: &'a [PolicyRollout],
    /// Run seed and learner initialisations: they name the recording.
    pub seed: u64,
    pub seeds: usize,
    /// The command's arguments, logged as the recording's properties.
    pub properties: &'a str,
    /// The experiment's tables and the rollout outcomes, as Markdown.
    pub tables_markdown: &'a str,
    pub outcomes_markdown: &'a str,
}

/// Write the recording of a robot run to `path` (atomically).
pub fn write(path: &Path, r: &RunRecording) -> anyhow::Result<()> {
    let run = r.run;
    let layout = [experiment_log::layout_entry(
        &run.result.experiment,
        "robot".to_string(),
        LABEL.to_string(),
    )];
    let recorder = Recorder::create(
        path,
        &format!("ilirl-robot-seed{}-{}", r.seed, r.seeds),
        "ilirl robot",
        blueprint_with(
            vec![
                record_robot::rollouts_tab("r-cirl", "anti-r"),
                record_robot::states_tab(),
            ],
            &layout,
        ),
    )?;
    recorder.log_properties("robot", r.seed, r.properties)?;
    let curricula = experiment_log::teacher_orders(&run.result);
    record_robot::log_scene(&recorder, &ilirl_sim::SceneParams::default().workspace())?;
    record_robot::log_states(&recorder, &state_view(run, curricula)?)?;
    record_robot::log_rollout_pairs(
        &recorder,
        ilirl_robot::PANDA_SPOON_URDF,
        &rollout_pairs(r.rollouts),
        r.outcomes_markdown,
    )?;
    experiment_log::record_experiment(&recorder, "robot", LABEL, &run.result, &run.summary)?;
    let expected = expected_reward(run);
    record_robot::log_expected_reward(&recorder, expected.demonstrations, &expected.curves)?;
    recorder.log_tables(r.tables_markdown)?;
    recorder.finish()
}

/// The paper's video: the curriculum (R-CIRL) and anticurriculum (anti-R) learners side by
/// side from the same start, after one step and at the end of training.
fn rollout_pairs(rolled: &[PolicyRollout]) -> record_robot::RolloutPairs<'_> {
    let mut segments = Vec::new();
    for when in ["1", "final"] {
        let left: Vec<_> = rolled
            .iter()
            .filter(|r| r.policy == format!("r-cirl@{when}"))
            .collect();
        let right: Vec<_> = rolled
            .iter()
            .filter(|r| r.policy == format!("anti-r@{when}"))
            .collect();
        for (a, b) in left.iter().zip(&right) {
            segments.push((
                format!(
                    "{} from demonstration {}'s start",
                    if when == "1" {
                        "after one step"
                    } else {
                        "final policy"
                    },
                    a.start_episode
                ),
                a.rollout.samples.as_slice(),
                b.rollout.samples.as_slice(),
            ));
        }
    }
    record_robot::RolloutPairs { segments }
}

/// The state space seen from the tray: forward kinematics of each component mean, and the
/// joint covariance pushed through the tray position's Jacobian.
pub fn state_view(
    run: &RobotRun,
    curricula: Vec<(String, Vec<usize>)>,
) -> anyhow::Result<record_robot::StateView> {
    let chain = ilirl_robot::panda_chain()?;
    let d = &run.discretisation;
    let tray = |q: &[f64]| -> anyhow::Result<nalgebra::Vector3<f64>> {
        Ok(chain.tip_pose(q)?.translation.vector)
    };
    let mut tray_positions = Vec::new();
    let mut tray_covariances = Vec::new();
    for (mean, cov) in d.means.iter().zip(&d.covariances) {
        let (pose, jacobian) = chain.tip_jacobian(mean)?;
        let p = pose.translation.vector;
        tray_positions.push([p.x, p.y, p.z]);
        let jac = nalgebra::SMatrix::<f64, 3, 7>::from_fn(|i, j| jacobian[(i, j)]);
        let sigma = nalgebra::SMatrix::<f64, 7, 7>::from_fn(|i, j| cov[i][j]);
        let c = jac * sigma * jac.transpose();
        tray_covariances.push([
            [c[(0, 0)], c[(0, 1)], c[(0, 2)]],
            [c[(1, 0)], c[(1, 1)], c[(1, 2)]],
            [c[(2, 0)], c[(2, 1)], c[(2, 2)]],
        ]);
    }
    let n = d.n_states();
    let adjacent = (0..n)
        .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
        .filter(|&(i, j)| d.adjacent[i][j])
        .collect();
    let mut demo_paths = Vec::new();
    for id in &run.robot.demo_episode_ids {
        let Some(e) = run.episodes.iter().find(|e| e.id == *id) else {
            continue;
        };
        // Every 4th sample is plenty for a path drawn at 1.5 mm.
        let path = e
            .states
            .iter()
            .step_by(4)
            .map(|q| tray(q).map(|p| [p.x, p.y, p.z]))
            .collect::<anyhow::Result<Vec<_>>>()?;
        demo_paths.push((*id, path));
    }
    Ok(record_robot::StateView {
        tray_positions,
        tray_covariances,
        adjacent,
        reward: d.reward.clone(),
        goal: d.goal,
        demo_paths,
        curricula,
    })
}
