//! The scripted demonstrator and the free-recording phase (Appendix C's two recording phases),
//! run in the physics scene.
//!
//! The plans come from `ilirl_robot::control::plan` (Cartesian paths through the IK around the
//! obstacle, tipping above the cup) timed by `ilirl_robot::control::timing` (minimum jerk
//! under joint- and tray-speed caps); here the motorised arm follows them in the simulator,
//! which records what a robot's joint encoders would report, and an episode whose plan the arm
//! could not follow is planned again.
//!
//! Every episode builds its own [`Scene`] and draws from its own random stream, so episodes run
//! in parallel and the result does not depend on the thread count.

use rayon::prelude::*;

use super::{Scene, SceneParams, SimError};
use ilirl_core::seed;
use ilirl_robot::control::plan::{Planner, Script, plan_demonstration, plan_exploration};
use ilirl_robot::{DOF, Ik, SerialChain, tilt_rad};

// The session's settings and plain data live with the planning and the episodes in
// ilirl-robot; they are the inputs and outputs of `record_session`.
pub use ilirl_robot::control::plan::DemoParams;
pub use ilirl_robot::episode::{
    Episode, EpisodeKind, Phase, Route, Sample, Session, SessionCounts,
};

/// Records `params.explorations` exploration episodes and `params.demos` demonstrations with
/// the embedded URDF.
pub fn record_session(
    scene_params: &SceneParams,
    params: &DemoParams,
    seed: u64,
) -> Result<Session, SimError> {
    record_session_with(ilirl_robot::PANDA_SPOON_URDF, scene_params, params, seed)
}

/// [`record_session`] with the robot from `urdf` (text; it must hold the Panda chain and the
/// spoon frame, checked before any episode runs).
pub fn record_session_with(
    urdf: &str,
    scene_params: &SceneParams,
    params: &DemoParams,
    seed: u64,
) -> Result<Session, SimError> {
    scene_params.check()?;
    params.check()?;
    Scene::from_urdf_str(urdf, scene_params)?;
    let n = params.explorations + params.demos;
    let episodes = (0..n)
        .into_par_iter()
        .map(|i| {
            let kind = if i < params.explorations {
                EpisodeKind::Exploration
            } else {
                EpisodeKind::Demonstration
            };
            record_episode(urdf, scene_params, params, seed, i as u32, kind)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Session { episodes })
}

/// Largest joint tracking error (measured vs commanded) a recording may have; beyond it the
/// arm could not execute the plan (a motor at its torque limit) and the episode is planned
/// again, as a person would redo a recording the robot could not follow.
const MAX_TRACKING_ERROR_RAD: f64 = 0.05;
/// Plans tried per episode before the last one is kept whatever its tracking.
const MAX_PLANS: usize = 5;

fn record_episode(
    urdf: &str,
    scene_params: &SceneParams,
    params: &DemoParams,
    seed: u64,
    id: u32,
    kind: EpisodeKind,
) -> Result<Episode, SimError> {
    let chain = ilirl_robot::panda_chain_from_str(urdf)?;
    let planner = Planner::new(&chain, Ik::default(), scene_params.workspace());
    let mut rng = seed::stream(seed, "sim-episode", id as u64);
    let mut plans = 0;
    loop {
        plans += 1;
        let script = match kind {
            EpisodeKind::Demonstration => plan_demonstration(&planner, params, &mut rng)?,
            EpisodeKind::Exploration => plan_exploration(&planner, params, &mut rng)?,
        };
        let (mut episode, tracking) =
            simulate_script(urdf, scene_params, params, &chain, &script, id, kind)?;
        if tracking <= MAX_TRACKING_ERROR_RAD || plans == MAX_PLANS {
            episode.replans = plans - 1;
            episode.max_tracking_error_rad = tracking;
            return Ok(episode);
        }
    }
}

/// Run a planned episode in a fresh scene; also returns the largest tracking error.
fn simulate_script(
    urdf: &str,
    scene_params: &SceneParams,
    params: &DemoParams,
    chain: &SerialChain,
    script: &Script,
    id: u32,
    kind: EpisodeKind,
) -> Result<(Episode, f64), SimError> {
    let mut scene = Scene::from_urdf_str(urdf, scene_params)?;
    let mut tracking: f64 = 0.0;
    let mut q0 = [0.0; DOF];
    q0.copy_from_slice(&script.segments[0].1.waypoints()[0][..DOF]);
    scene.set_initial_configuration(&q0)?;

    let dt = scene.dt_secs();
    let limits = chain.limits();
    let mut samples = Vec::new();
    let mut prev_q = scene.joint_positions();
    let mut prev_t = 0.0;
    let mut step: u64 = 0;
    let mut dropped = false;
    let mut max_tilt: f64 = 0.0;
    let mut within_limits = true;
    for (phase, timed) in &script.segments {
        let n = (timed.duration_secs() / dt).ceil() as u64;
        for i in 0..n {
            let target = timed.at((i + 1) as f64 * dt);
            scene.set_joint_targets(&target)?;
            scene.step();
            step += 1;
            let q = scene.joint_positions();
            for (a, b) in q.iter().zip(&target) {
                tracking = tracking.max((a - b).abs());
            }
            within_limits &= q
                .iter()
                .zip(&limits)
                .all(|(&v, l)| v >= l.lower_rad - 1e-3 && v <= l.upper_rad + 1e-3);
            let transit = matches!(phase, Phase::Settle | Phase::Transit);
            if transit {
                let tilt = tilt_rad(&scene.spoon_frame()).to_degrees();
                max_tilt = max_tilt.max(tilt);
                dropped |= !scene.ball_in_spoon();
            }
            if step.is_multiple_of(params.record_every_steps as u64) {
                let t = step as f64 * dt;
                let mut qdot = [0.0; DOF];
                for j in 0..DOF {
                    qdot[j] = (q[j] - prev_q[j]) / (t - prev_t);
                }
                samples.push(Sample {
                    t_secs: t,
                    q_rad: q,
                    qdot_rad_s: qdot,
                    ball: scene.ball_pose(),
                    tilt_deg: tilt_rad(&scene.spoon_frame()).to_degrees(),
                    phase: *phase,
                });
                prev_q = q;
                prev_t = t;
            }
        }
    }
    let episode = Episode {
        id,
        kind,
        route: script.route,
        samples,
        ball_in_cup: kind == EpisodeKind::Demonstration && scene.ball_in_cup(),
        dropped_in_transit: dropped,
        max_transit_tilt_deg: max_tilt,
        within_limits,
        planned_clearance_m: script.clearance_m,
        replans: 0,
        max_tracking_error_rad: tracking,
    };
    Ok((episode, tracking))
}
