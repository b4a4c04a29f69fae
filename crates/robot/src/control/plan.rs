//! Cartesian planning of the scripted demonstrator and the free-recording phase (Appendix C's
//! two recording phases), without a simulator.
//!
//! A demonstration starts from a random tray position in the start region (spoon horizontal),
//! carries the ball around the obstacle along one of three routes (over it, round its near
//! side, round its far side; the via points jitter), stops above the cup, then tips the tray
//! about its own centre until the ball would roll out into the cup. An exploration episode
//! visits random horizontal-spoon poses across the free-recording region without doing the
//! task. Both are planned in Cartesian space and turned into joint waypoints by the
//! damped-least-squares IK (each solution seeds the next, so the joint path is continuous and
//! the limits are respected); a path is kept only if the arm's checked spheres clear the
//! obstacle, the cup and the table by a margin. The waypoints are timed by `timing` into a
//! [`Script`], which the simulator (`ilirl-sim`'s `demo`) follows with the motorised arm.
//!
//! Must not import: rapier, rerun, any crate above ilirl-robot.

use nalgebra::Vector3;
use rand::Rng;

use super::timing::{SpeedCaps, Timed};
use crate::episode::{Phase, Route};
use crate::workspace::Workspace;
use crate::{self as robot, Ik, KinematicsError, SerialChain, tilt_rad};
use ilirl_core::seed;

/// Why a demonstration or exploration could not be planned.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A setting of [`DemoParams`] (the `simulate` command's) is out of range.
    #[error("simulation parameter {name} = {value} is out of range: expected {expected}")]
    Parameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// Consecutive IK solutions 1 cm apart differ by more than 0.15 rad in a joint, or the
    /// tray tilts more than 1 degree halfway between them: the IK switched branch.
    #[error("planning failed: the IK jumped between neighbouring waypoints")]
    IkJump { jump_rad: f64, mid_tilt_rad: f64 },
    /// No attempt gave a path clear of the obstacle, the cup and the table (for exploration:
    /// with all its legs).
    #[error("planning failed: no {episode} path clears the obstacle in {attempts} attempts")]
    NoClearPath {
        episode: &'static str,
        attempts: usize,
    },
    #[error(transparent)]
    Kinematics {
        #[from]
        source: KinematicsError,
    },
}

/// Settings of the recording session: how many episodes, the recording rate, and the
/// planned motion's speed caps and tip angle.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoParams {
    /// Number of demonstrations (the paper recorded 33).
    pub demos: usize,
    /// Number of exploration episodes (the free-recording phase).
    pub explorations: usize,
    /// Random poses visited per exploration episode.
    pub exploration_waypoints: usize,
    /// Record one sample every this many physics steps (4 at 240 Hz: 60 Hz).
    pub record_every_steps: usize,
    /// Joint speed cap of the planned motion, rad/s (the Panda allows 2.175-2.61).
    pub max_joint_speed_rad_s: f64,
    /// Tray speed cap of the planned motion, m/s.
    pub max_tray_speed_m_s: f64,
    /// Final tilt of the tray when pouring, degrees.
    pub tip_angle_deg: f64,
}

impl Default for DemoParams {
    fn default() -> Self {
        Self {
            demos: 33,
            explorations: 12,
            exploration_waypoints: 6,
            record_every_steps: 4,
            max_joint_speed_rad_s: 0.6,
            max_tray_speed_m_s: 0.25,
            tip_angle_deg: 100.0,
        }
    }
}

impl DemoParams {
    /// Checks every field against its range (named in the error).
    pub fn check(&self) -> Result<(), PlanError> {
        let bad = |name, value: f64, expected| {
            Err(PlanError::Parameter {
                name,
                value,
                expected,
            })
        };
        if self.demos > 10_000 {
            return bad("demos", self.demos as f64, "at most 10000");
        }
        if self.explorations > 10_000 {
            return bad("explorations", self.explorations as f64, "at most 10000");
        }
        if !(1..=100).contains(&self.exploration_waypoints) {
            return bad(
                "exploration_waypoints",
                self.exploration_waypoints as f64,
                "1..=100",
            );
        }
        if !(1..=240).contains(&self.record_every_steps) {
            return bad(
                "record_every_steps",
                self.record_every_steps as f64,
                "1..=240",
            );
        }
        let v = self.max_joint_speed_rad_s;
        if !(v.is_finite() && v > 0.0 && v <= 2.175) {
            return bad(
                "max_joint_speed_rad_s",
                v,
                "in (0, 2.175] rad/s (the Panda's slowest joint limit)",
            );
        }
        let v = self.max_tray_speed_m_s;
        if !(v.is_finite() && v > 0.0 && v <= 1.0) {
            return bad("max_tray_speed_m_s", v, "in (0, 1] m/s");
        }
        let a = self.tip_angle_deg;
        if !(a.is_finite() && (60.0..=150.0).contains(&a)) {
            return bad("tip_angle_deg", a, "in [60, 150] degrees");
        }
        Ok(())
    }

    /// The speed caps of the planned motion.
    pub fn speed_caps(&self) -> SpeedCaps {
        SpeedCaps {
            joint_rad_s: self.max_joint_speed_rad_s,
            tray_m_s: self.max_tray_speed_m_s,
        }
    }
}

/// Spheres on the arm checked against the obstacle: (link, offset in the link frame, radius).
const CLEARANCE_POINTS: [(&str, [f64; 3], f64); 10] = [
    (robot::BOWL_FRAME, [0.0, 0.0, 0.01], 0.05),
    // The spoon handle, halfway between flange and tray.
    (robot::BOWL_FRAME, [-0.09, 0.0, 0.0], 0.03),
    (robot::FLANGE_LINK, [0.0, 0.0, 0.0], 0.06),
    ("panda_link7", [0.0, 0.0, 0.0], 0.07),
    ("panda_link6", [0.0, 0.0, 0.0], 0.08),
    ("panda_link5", [0.0, 0.0, -0.1], 0.07),
    ("panda_link5", [0.0, 0.0, -0.2], 0.07),
    ("panda_link4", [0.0, 0.0, 0.0], 0.08),
    ("panda_link3", [0.0, 0.0, 0.0], 0.08),
    ("panda_link3", [0.0, 0.0, -0.15], 0.07),
];

/// Largest joint change between IK solutions 1 cm apart, radians.
const MAX_STEP_JUMP_RAD: f64 = 0.15;
/// Largest tray tilt halfway between two such solutions, radians (1 degree).
const MAX_MID_TILT_RAD: f64 = 0.0175;

/// Safety margin kept between the checked spheres and the obstacle, metres.
const MARGIN_M: f64 = 0.02;

/// Attempts (start, route and via points drawn afresh) before a plan gives up.
const ATTEMPTS: usize = 40;

/// Plans horizontal-spoon paths of the chain's tip through the IK and checks them against the
/// workspace.
#[derive(Debug, Clone)]
pub struct Planner<'a> {
    chain: &'a SerialChain,
    ik: Ik,
    workspace: Workspace,
}

impl<'a> Planner<'a> {
    /// A planner for `chain` (the Panda from base to tray, [`crate::panda_chain`]) in
    /// `workspace`, solving the IK with `ik`.
    pub fn new(chain: &'a SerialChain, ik: Ik, workspace: Workspace) -> Self {
        Self {
            chain,
            ik,
            workspace,
        }
    }

    /// Smallest distance between the arm's checked spheres and the obstacle, the cup (as its
    /// bounding box) and the table top, metres (negative: overlapping).
    pub fn clearance(&self, q: &[f64]) -> f64 {
        let cup = Vector3::from(self.workspace.cup_floor_center_m);
        let r = self.workspace.cup_inner_radius_m + 0.005;
        let h = 0.5 * self.workspace.cup_height_m;
        let boxes = [
            (
                Vector3::from(self.workspace.obstacle_center_m),
                Vector3::from(self.workspace.obstacle_half_extents_m),
            ),
            (cup + Vector3::new(0.0, 0.0, h), Vector3::new(r, r, h)),
        ];
        let mut best = f64::INFINITY;
        for (link, offset, radius) in CLEARANCE_POINTS {
            let Ok(pose) = self.chain.link_pose(link, q) else {
                continue;
            };
            let p = pose * nalgebra::Point3::from(Vector3::from(offset));
            for (c, half) in &boxes {
                let d = (p.coords - c).abs() - half;
                let outside = d.map(|v| v.max(0.0)).norm();
                let inside = d.max().min(0.0);
                best = best.min(outside + inside - radius);
            }
            best = best.min(p.z - radius);
        }
        best
    }

    /// IK along the straight Cartesian segments through `points` (tray normal up), every
    /// `step_m`; each solution seeds the next. Returns the joint waypoints (the first is `q0`).
    pub fn cartesian_path(
        &self,
        q0: &[f64],
        points: &[Vector3<f64>],
        step_m: f64,
    ) -> Result<Vec<Vec<f64>>, PlanError> {
        let mut out = vec![q0.to_vec()];
        let mut q = q0.to_vec();
        for pair in points.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let n = ((b - a).norm() / step_m).ceil().max(1.0) as usize;
            for k in 1..=n {
                let p = a + (b - a) * (k as f64 / n as f64);
                let next = self.chain.ik_horizontal(p, &q, &self.ik)?;
                // Consecutive solutions must be close: a jump means the IK switched branch,
                // and the joint-space interpolation between them would swing the tray.
                let jump = next
                    .iter()
                    .zip(&q)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                let mid: Vec<f64> = next.iter().zip(&q).map(|(x, y)| 0.5 * (x + y)).collect();
                let mid_tilt = self
                    .chain
                    .tip_pose(&mid)
                    .map_or(f64::INFINITY, |t| tilt_rad(&t));
                if jump > MAX_STEP_JUMP_RAD || mid_tilt > MAX_MID_TILT_RAD {
                    return Err(PlanError::IkJump {
                        jump_rad: jump,
                        mid_tilt_rad: mid_tilt,
                    });
                }
                q = next;
                out.push(q.clone());
            }
        }
        Ok(out)
    }
}

/// Joint waypoints that tip the tray about its centre `at`: the tray normal turns from +z
/// towards `pour` up to the tip angle, in 2.5 degree steps.
fn tip_path(
    planner: &Planner,
    params: &DemoParams,
    q_above: &[f64],
    at: Vector3<f64>,
    pour: Vector3<f64>,
) -> Result<Vec<Vec<f64>>, PlanError> {
    let mut tip = vec![q_above.to_vec()];
    let mut q = q_above.to_vec();
    let steps = (params.tip_angle_deg / 2.5).ceil() as usize;
    for k in 1..=steps {
        let a = params.tip_angle_deg.to_radians() * k as f64 / steps as f64;
        let normal = Vector3::z() * a.cos() + pour * a.sin();
        q = planner.chain.ik_pointing(at, normal, &q, &planner.ik)?;
        tip.push(q.clone());
    }
    Ok(tip)
}

/// A random point in the axis-aligned box `[lo, hi]`.
fn uniform_in(rng: &mut seed::Rng, lo: [f64; 3], hi: [f64; 3]) -> Vector3<f64> {
    Vector3::new(
        rng.gen_range(lo[0]..=hi[0]),
        rng.gen_range(lo[1]..=hi[1]),
        rng.gen_range(lo[2]..=hi[2]),
    )
}

/// The start region of demonstrations (tray centre, world, metres): in front of the robot on
/// the side of the obstacle away from the cup.
const START_LO: [f64; 3] = [0.35, 0.05, 0.22];
const START_HI: [f64; 3] = [0.62, 0.35, 0.45];
/// The free-recording region (tray centre, world, metres).
const EXPLORE_LO: [f64; 3] = [0.28, -0.55, 0.14];
const EXPLORE_HI: [f64; 3] = [0.70, 0.40, 0.50];

/// An IK seed for a tray position: the typical pose turned towards it.
fn seed_towards(p: &Vector3<f64>, rng: &mut seed::Rng) -> Vec<f64> {
    let mut q = robot::Q_TYPICAL.to_vec();
    q[0] = p.y.atan2(p.x) + rng.gen_range(-0.15..=0.15);
    q[6] += rng.gen_range(-0.4..=0.4);
    q
}

/// A planned episode: joint targets in time order, as (phase, timed segment).
#[derive(Debug, Clone)]
pub struct Script {
    /// The segments in order; the first starts at the episode's initial configuration.
    pub segments: Vec<(Phase, Timed)>,
    /// How a demonstration passes the obstacle (`None` for exploration).
    pub route: Option<Route>,
    /// Smallest clearance of the planned path ([`Planner::clearance`]), metres.
    pub clearance_m: f64,
}

/// Plans a demonstration: start, route, transit above the cup and tipping, drawn from `rng`
/// until the path clears the obstacle (at most 40 attempts).
pub fn plan_demonstration(
    planner: &Planner,
    params: &DemoParams,
    rng: &mut seed::Rng,
) -> Result<Script, PlanError> {
    let workspace = planner.workspace;
    let cup = Vector3::from(workspace.cup_floor_center_m);
    let mut last_error = None;
    // Draw start, route and via points until the planned path clears the obstacle.
    for _attempt in 0..ATTEMPTS {
        let start = uniform_in(rng, START_LO, START_HI);
        let q_seed = seed_towards(&start, rng);
        let q0 = match planner.chain.ik_horizontal(start, &q_seed, &planner.ik) {
            Ok(q) => q,
            Err(e) => {
                last_error = Some(e.into());
                continue;
            }
        };
        let route = match rng.gen_range(0..3) {
            0 => Route::Over,
            1 => Route::NearSide,
            _ => Route::FarSide,
        };
        let above_z = cup.z + workspace.cup_height_m + rng.gen_range(0.10..=0.14);
        let via = via_points(route, &workspace, rng);
        // Pour direction: outwards from the robot, jittered; where the arm cannot tip that
        // way, the demonstrator turns to pour sideways or back. The tray centre sits upstream
        // so that the ball, leaving over the downhill wall, falls near the cup's axis.
        let yaw = rng.gen_range(-0.35..=0.35);
        let planned = plan_pour(
            planner,
            params,
            &q0,
            start,
            &via,
            above_z,
            yaw,
            &mut last_error,
        );
        let Some((transit, tip)) = planned else {
            continue;
        };
        let clearance = transit
            .iter()
            .chain(&tip)
            .map(|q| planner.clearance(q))
            .fold(f64::INFINITY, f64::min);
        if clearance < MARGIN_M {
            continue;
        }
        let (chain, caps) = (planner.chain, params.speed_caps());
        let q_end = tip[tip.len() - 1].clone();
        let segments = vec![
            (Phase::Settle, Timed::new(chain, vec![q0], caps, 0.5)),
            (Phase::Transit, Timed::new(chain, transit, caps, 1.0)),
            (Phase::Tip, Timed::new(chain, tip, caps, 1.2)),
            (Phase::Hold, Timed::new(chain, vec![q_end], caps, 1.2)),
        ];
        return Ok(Script {
            segments,
            route: Some(route),
            clearance_m: clearance,
        });
    }
    Err(last_error.unwrap_or(PlanError::NoClearPath {
        episode: "demonstration",
        attempts: ATTEMPTS,
    }))
}

/// The via points of `route` around the obstacle (world, metres), drawn from `rng`.
fn via_points(route: Route, workspace: &Workspace, rng: &mut seed::Rng) -> Vec<Vector3<f64>> {
    let obstacle = Vector3::from(workspace.obstacle_center_m);
    let half = Vector3::from(workspace.obstacle_half_extents_m);
    let top = obstacle.z + half.z;
    match route {
        Route::Over => {
            let z = top + rng.gen_range(0.14..=0.2);
            vec![
                Vector3::new(
                    obstacle.x + rng.gen_range(-0.05..=0.05),
                    obstacle.y + half.y + 0.12,
                    z,
                ),
                Vector3::new(
                    obstacle.x + rng.gen_range(-0.05..=0.05),
                    obstacle.y - half.y - 0.12,
                    z,
                ),
            ]
        }
        Route::NearSide => {
            let x = obstacle.x - half.x - rng.gen_range(0.10..=0.16);
            let z = rng.gen_range(0.2..=0.3);
            vec![
                Vector3::new(x, obstacle.y + half.y + 0.05, z),
                Vector3::new(x, obstacle.y - half.y - 0.05, z),
            ]
        }
        Route::FarSide => {
            let x = obstacle.x + half.x + rng.gen_range(0.12..=0.18);
            let z = top + rng.gen_range(0.02..=0.10);
            vec![
                Vector3::new(x, obstacle.y + half.y + 0.05, z),
                Vector3::new(x, obstacle.y - half.y - 0.05, z),
            ]
        }
    }
}

/// Joint waypoints, each a configuration in radians.
type JointPath = Vec<Vec<f64>>;

/// The transit through `via` to above the cup and the tip that pours: outwards from the robot
/// turned by `yaw`, else the first of the turns (45, 90, 135 and 180 degrees either way) the arm
/// can reach. Records the last planning error in `last_error`.
#[allow(clippy::too_many_arguments)]
fn plan_pour(
    planner: &Planner,
    params: &DemoParams,
    q0: &[f64],
    start: Vector3<f64>,
    via: &[Vector3<f64>],
    above_z: f64,
    yaw: f64,
    last_error: &mut Option<PlanError>,
) -> Option<(JointPath, JointPath)> {
    let cup = Vector3::from(planner.workspace.cup_floor_center_m);
    let radial = Vector3::new(cup.x, cup.y, 0.0).normalize();
    let mut planned = None;
    for turn in [0.0_f64, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0] {
        let pour =
            nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw + turn.to_radians())
                * radial;
        let above = Vector3::new(cup.x, cup.y, above_z) - pour * 0.035;
        let mut points = vec![start];
        points.extend(via.iter().copied());
        points.push(above);
        let transit = match planner.cartesian_path(q0, &points, 0.01) {
            Ok(w) => w,
            Err(e) => {
                *last_error = Some(e);
                continue;
            }
        };
        match tip_path(planner, params, &transit[transit.len() - 1], above, pour) {
            Ok(tip) => {
                planned = Some((transit, tip));
                break;
            }
            Err(e) => *last_error = Some(e),
        }
    }
    planned
}

/// Plans an exploration episode: a horizontal-spoon start and
/// [`DemoParams::exploration_waypoints`] legs to random poses in the free-recording
/// workspace, clear of the obstacle and the cup, drawn from `rng` (at most 40 attempts).
pub fn plan_exploration(
    planner: &Planner,
    params: &DemoParams,
    rng: &mut seed::Rng,
) -> Result<Script, PlanError> {
    let workspace = planner.workspace;
    let cup = Vector3::from(workspace.cup_floor_center_m);
    let keep_out = |p: &Vector3<f64>| {
        // Above the cup only with room to spare.
        let dxy = ((p.x - cup.x).powi(2) + (p.y - cup.y).powi(2)).sqrt();
        dxy < workspace.cup_inner_radius_m + 0.1 && p.z < cup.z + workspace.cup_height_m + 0.08
    };
    let mut last_error = None;
    for _attempt in 0..ATTEMPTS {
        let start = uniform_in(rng, EXPLORE_LO, EXPLORE_HI);
        if keep_out(&start) {
            continue;
        }
        let q_seed = seed_towards(&start, rng);
        let Ok(q0) = planner.chain.ik_horizontal(start, &q_seed, &planner.ik) else {
            continue;
        };
        if planner.clearance(&q0) < MARGIN_M {
            continue;
        }
        let mut waypoints = vec![q0.clone()];
        let mut here = start;
        let mut q = q0.clone();
        let mut clearance = planner.clearance(&q0);
        let mut legs = 0;
        for _try in 0..200 {
            if legs == params.exploration_waypoints {
                break;
            }
            let next = uniform_in(rng, EXPLORE_LO, EXPLORE_HI);
            if keep_out(&next) || (next - here).norm() < 0.1 {
                continue;
            }
            let leg = match planner.cartesian_path(&q, &[here, next], 0.01) {
                Ok(w) => w,
                Err(e) => {
                    last_error = Some(e);
                    continue;
                }
            };
            let leg_clearance = leg
                .iter()
                .map(|q| planner.clearance(q))
                .fold(f64::INFINITY, f64::min);
            if leg_clearance < MARGIN_M {
                continue;
            }
            clearance = clearance.min(leg_clearance);
            q = leg[leg.len() - 1].clone();
            waypoints.extend(leg.into_iter().skip(1));
            here = next;
            legs += 1;
        }
        if legs < params.exploration_waypoints {
            continue;
        }
        let (chain, caps) = (planner.chain, params.speed_caps());
        let segments = vec![
            (Phase::Settle, Timed::new(chain, vec![q0], caps, 0.5)),
            (Phase::Transit, Timed::new(chain, waypoints, caps, 1.0)),
        ];
        return Ok(Script {
            segments,
            route: None,
            clearance_m: clearance,
        });
    }
    Err(last_error.unwrap_or(PlanError::NoClearPath {
        episode: "exploration",
        attempts: ATTEMPTS,
    }))
}
