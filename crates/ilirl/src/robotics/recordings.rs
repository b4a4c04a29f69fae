//! Between the simulator's episodes and MCAP files: stamps, metadata and joint order.

use std::path::Path;

use ilirl_io::mcap_ros2::{self, EpisodeKind, EpisodeMeta, JointSample, PoseSample, RecordingInfo};
use ilirl_record::{Recorder, robot as record_robot};
use ilirl_robot::{BASE_LINK, PANDA_JOINTS};
use ilirl_sim::SceneParams;
use ilirl_sim::demo::{self, Session};

/// Stamp of the first sample: 2020-11-16 00:00:00 UTC (the paper's conference, CoRL 2020), a
/// fixed date so that recordings are reproducible and look like a robot's wall-clock stamps.
pub const FIRST_STAMP_NS: u64 = 1_605_484_800 * 1_000_000_000;
/// Gap between consecutive episodes, nanoseconds (a person resetting the scene).
pub const EPISODE_GAP_NS: u64 = 2_000_000_000;

fn secs_to_ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// The session's episodes as MCAP episodes: one after another on one clock.
pub fn to_mcap(session: &Session) -> Vec<mcap_ros2::Episode> {
    let mut offset = FIRST_STAMP_NS;
    let mut out = Vec::with_capacity(session.episodes.len());
    for e in &session.episodes {
        let stamp = |t: f64| offset + secs_to_ns(t);
        let joints: Vec<JointSample> = e
            .samples
            .iter()
            .map(|s| JointSample {
                stamp_ns: stamp(s.t_secs),
                position: s.q_rad.to_vec(),
                velocity: s.qdot_rad_s.to_vec(),
                // The simulator's motors do not report torques the way Franka's sensors do;
                // an empty effort sequence is what ROS uses for "not measured".
                effort: Vec::new(),
            })
            .collect();
        let ball: Vec<PoseSample> = e
            .samples
            .iter()
            .map(|s| {
                let p = s.ball.translation.vector;
                let q = s.ball.rotation.into_inner();
                PoseSample {
                    stamp_ns: stamp(s.t_secs),
                    position: [p.x, p.y, p.z],
                    orientation_xyzw: [q.i, q.j, q.k, q.w],
                }
            })
            .collect();
        let start_ns = offset;
        let end_ns = joints.last().map_or(offset, |j| j.stamp_ns);
        out.push(mcap_ros2::Episode {
            meta: EpisodeMeta {
                id: e.id,
                kind: match e.kind {
                    demo::EpisodeKind::Exploration => EpisodeKind::Exploration,
                    demo::EpisodeKind::Demonstration => EpisodeKind::Demonstration,
                },
                ball_in_cup: e.ball_in_cup,
                start_ns,
                end_ns,
            },
            joints,
            ball,
        });
        offset = end_ns + EPISODE_GAP_NS;
    }
    out
}

/// Write the session to `path` as a ROS 2 MCAP recording (atomically).
pub fn write_mcap(path: &Path, session: &Session, seed: u64) -> anyhow::Result<()> {
    let episodes = to_mcap(session);
    let info = RecordingInfo {
        joint_names: &PANDA_JOINTS,
        frame_id: BASE_LINK,
        seed,
        generator: "ilirl simulate (scripted demonstrator in rapier3d)",
    };
    mcap_ros2::write_file(path, &info, &episodes)
}

/// Write the session to `path` as a Rerun recording (atomically).
pub fn write_rrd(
    path: &Path,
    urdf: &str,
    session: &Session,
    scene: &SceneParams,
    seed: u64,
    command: &str,
) -> anyhow::Result<()> {
    let rec = Recorder::create(
        path,
        &format!("ilirl-simulate-seed-{seed}"),
        "ilirl simulate",
        record_robot::blueprint(),
    )?;
    rec.log_properties(command, seed, "{}")?;
    record_robot::log_scene(&rec, scene)?;
    record_robot::log_session(&rec, urdf, session, EPISODE_GAP_NS as f64 * 1e-9)?;
    rec.finish()
}

/// The state space seen from the tray: forward kinematics of each component mean, and the
/// joint covariance pushed through the tray position's Jacobian.
pub fn state_view(
    run: &super::pipeline::RobotRun,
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
