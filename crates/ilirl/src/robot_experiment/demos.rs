//! The simulated demonstrations and free recordings as files: ROS 2 MCAP (stamps, metadata and
//! joint order), a Rerun recording of the session, and the session's outcome summary.

use std::path::Path;

use serde::Serialize;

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
    record_robot::log_scene(&rec, &scene.workspace())?;
    record_robot::log_session(&rec, urdf, session, EPISODE_GAP_NS as f64 * 1e-9)?;
    rec.finish()
}

/// Robot time simulated in the session: the sum of the episodes' durations, seconds.
pub fn simulated_secs(session: &Session) -> f64 {
    session
        .episodes
        .iter()
        .map(|e| e.samples.last().map_or(0.0, |s| s.t_secs))
        .sum()
}

/// The outcome counts of a simulated session, as `ilirl simulate --summary` writes them.
///
/// Fields are in alphabetical order, the order of the JSON's keys.
#[derive(Debug, Clone, Serialize)]
pub struct SessionSummary {
    /// Demonstrations that delivered the ball into the cup.
    pub ball_in_cup: usize,
    pub demonstrations: usize,
    pub dropped_in_transit: usize,
    pub explorations: usize,
    pub max_tracking_error_rad: f64,
    pub max_transit_tilt_deg: f64,
    pub min_planned_clearance_m: f64,
    pub out_of_joint_limits: usize,
    /// Plans discarded because the arm could not follow them.
    pub replans: usize,
    pub routes: RouteCounts,
    pub samples: usize,
    pub seed: u64,
    /// See [`simulated_secs`].
    pub simulated_secs: f64,
    pub transit_tilt_over_10_deg: usize,
}

/// Demonstrations per route around the obstacle (fields in the JSON's key order).
#[derive(Debug, Clone, Serialize)]
pub struct RouteCounts {
    #[serde(rename = "far-side")]
    pub far_side: usize,
    #[serde(rename = "near-side")]
    pub near_side: usize,
    pub over: usize,
}

impl SessionSummary {
    /// The summary of `session`, simulated with run seed `seed`.
    pub fn new(session: &Session, seed: u64) -> Self {
        let c = session.counts();
        let routes = |r: &str| {
            session
                .demonstrations()
                .filter(|e| e.route.map(|x| x.as_str()) == Some(r))
                .count()
        };
        Self {
            ball_in_cup: c.in_cup,
            demonstrations: c.demonstrations,
            dropped_in_transit: c.dropped_in_transit,
            explorations: c.explorations,
            max_tracking_error_rad: c.max_tracking_error_rad,
            max_transit_tilt_deg: c.max_transit_tilt_deg,
            min_planned_clearance_m: c.min_clearance_m,
            out_of_joint_limits: c.out_of_limits,
            replans: c.replans,
            routes: RouteCounts {
                far_side: routes("far-side"),
                near_side: routes("near-side"),
                over: routes("over"),
            },
            samples: c.samples,
            seed,
            simulated_secs: simulated_secs(session),
            transit_tilt_over_10_deg: c.tilted_over_10_deg,
        }
    }
}
