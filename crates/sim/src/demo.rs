//! The scripted demonstrator and the free-recording phase (Appendix C's two recording phases),
//! run in the physics scene.
//!
//! A demonstration starts from a random tray position in the start region (spoon horizontal,
//! ball at rest in the tray), carries the ball around the obstacle along one of three routes
//! (over it, round its near side, round its far side; the via points jitter), stops above the
//! cup, then tips the tray about its own centre until the ball rolls out into the cup. An
//! exploration episode visits random horizontal-spoon poses across the workspace without doing
//! the task. Both are planned in Cartesian space, turned into joint waypoints by the
//! damped-least-squares IK (each solution seeds the next, so the joint path is continuous and
//! the limits are respected), timed with a minimum-jerk profile under joint- and tray-speed
//! caps, and followed by the motorised arm in the simulator, which records what a robot's joint
//! encoders would report.
//!
//! Every episode builds its own [`Scene`] and draws from its own random stream, so episodes run
//! in parallel and the result does not depend on the thread count.

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rayon::prelude::*;

use super::{Scene, SceneParams, SimError};
use ilirl_core::seed;
use ilirl_robot::{self as robot, DOF, Ik, SerialChain, tilt_rad};

/// What an episode is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EpisodeKind {
    /// Free recording: moving around with the spoon horizontal, not doing the task.
    Exploration,
    /// The task: carry the ball around the obstacle and tip it into the cup.
    Demonstration,
}

/// The way a demonstration passes the obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Route {
    Over,
    NearSide,
    FarSide,
}

impl Route {
    pub fn as_str(self) -> &'static str {
        match self {
            Route::Over => "over",
            Route::NearSide => "near-side",
            Route::FarSide => "far-side",
        }
    }
}

/// What the script was doing when a sample was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Holding the start pose while the ball settles.
    Settle,
    /// Moving with the spoon horizontal (the whole of an exploration episode).
    Transit,
    /// Tipping the tray above the cup.
    Tip,
    /// Holding the tipped pose while the ball lands.
    Hold,
}

/// One recorded sample (the recording rate is [`DemoParams::record_every_steps`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Simulated time since the episode began, seconds.
    pub t_secs: f64,
    /// Measured joint angles, radians.
    pub q_rad: [f64; DOF],
    /// Joint velocities from the difference of consecutive measured angles, rad/s.
    pub qdot_rad_s: [f64; DOF],
    /// World pose of the ball.
    pub ball: Isometry3<f64>,
    /// Angle between the tray normal and the vertical, degrees.
    pub tilt_deg: f64,
    pub phase: Phase,
}

/// A recorded episode and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    pub id: u32,
    pub kind: EpisodeKind,
    /// How a demonstration passed the obstacle (`None` for exploration).
    pub route: Option<Route>,
    pub samples: Vec<Sample>,
    /// The ball ended inside the cup.
    pub ball_in_cup: bool,
    /// The ball left the tray before the tipping began.
    pub dropped_in_transit: bool,
    /// Largest tray tilt while moving with the ball (settle and transit), degrees.
    pub max_transit_tilt_deg: f64,
    /// Every measured joint angle stayed within the URDF limits.
    pub within_limits: bool,
    /// Smallest distance between the arm's checked points and the obstacle box (the points'
    /// radii subtracted), over the planned path, metres.
    pub planned_clearance_m: f64,
    /// Plans discarded because the simulated arm could not follow them (tracking error above
    /// 0.05 rad: a motor at its torque limit).
    pub replans: usize,
    /// Largest |measured - commanded| joint angle of the kept recording, radians.
    pub max_tracking_error_rad: f64,
}

/// Settings of the recording session.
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
    fn check(&self) -> Result<(), SimError> {
        let bad = |name, value: f64, expected| {
            Err(SimError::Parameter {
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
}

/// A whole recording session: explorations first (ids 0..), then demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    pub episodes: Vec<Episode>,
}

impl Session {
    pub fn demonstrations(&self) -> impl Iterator<Item = &Episode> {
        self.episodes
            .iter()
            .filter(|e| e.kind == EpisodeKind::Demonstration)
    }

    /// The outcome counts over all episodes.
    pub fn counts(&self) -> SessionCounts {
        let mut c = SessionCounts::default();
        for e in &self.episodes {
            let demo = e.kind == EpisodeKind::Demonstration;
            if demo {
                c.demonstrations += 1;
                c.in_cup += usize::from(e.ball_in_cup);
            } else {
                c.explorations += 1;
            }
            c.dropped_in_transit += usize::from(e.dropped_in_transit);
            c.out_of_limits += usize::from(!e.within_limits);
            c.tilted_over_10_deg += usize::from(e.max_transit_tilt_deg >= 10.0);
            c.max_transit_tilt_deg = c.max_transit_tilt_deg.max(e.max_transit_tilt_deg);
            c.samples += e.samples.len();
            c.min_clearance_m = c.min_clearance_m.min(e.planned_clearance_m);
            c.replans += e.replans;
            c.max_tracking_error_rad = c.max_tracking_error_rad.max(e.max_tracking_error_rad);
        }
        c
    }
}

/// Outcome counts over a session (exploration and demonstrations together unless named).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionCounts {
    pub demonstrations: usize,
    pub explorations: usize,
    /// Demonstrations that delivered the ball into the cup.
    pub in_cup: usize,
    pub dropped_in_transit: usize,
    pub out_of_limits: usize,
    pub tilted_over_10_deg: usize,
    pub max_transit_tilt_deg: f64,
    pub samples: usize,
    pub min_clearance_m: f64,
    /// Plans discarded because the arm could not follow them.
    pub replans: usize,
    pub max_tracking_error_rad: f64,
}

impl Default for SessionCounts {
    fn default() -> Self {
        Self {
            demonstrations: 0,
            explorations: 0,
            in_cup: 0,
            dropped_in_transit: 0,
            out_of_limits: 0,
            tilted_over_10_deg: 0,
            max_transit_tilt_deg: 0.0,
            samples: 0,
            min_clearance_m: f64::INFINITY,
            replans: 0,
            max_tracking_error_rad: 0.0,
        }
    }
}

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

struct Planner<'a> {
    chain: &'a SerialChain,
    ik: Ik,
    scene: &'a SceneParams,
}

impl Planner<'_> {
    /// Smallest distance between the arm's checked spheres and the obstacle, the cup (as its
    /// bounding box) and the table top, metres (negative: overlapping).
    fn clearance(&self, q: &[f64]) -> f64 {
        let cup = Vector3::from(self.scene.cup_floor_center_m);
        let r = self.scene.cup_inner_radius_m + 0.005;
        let h = 0.5 * self.scene.cup_height_m;
        let boxes = [
            (
                Vector3::from(self.scene.obstacle_center_m),
                Vector3::from(self.scene.obstacle_half_extents_m),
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
    fn cartesian_path(
        &self,
        q0: &[f64],
        points: &[Vector3<f64>],
        step_m: f64,
    ) -> Result<Vec<Vec<f64>>, SimError> {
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
                    return Err(SimError::Planning {
                        what: "the IK jumped between neighbouring waypoints",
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
) -> Result<Vec<Vec<f64>>, SimError> {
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
/// The free-recording workspace.
const EXPLORE_LO: [f64; 3] = [0.28, -0.55, 0.14];
const EXPLORE_HI: [f64; 3] = [0.70, 0.40, 0.50];

/// An IK seed for a tray position: the typical pose turned towards it.
fn seed_towards(p: &Vector3<f64>, rng: &mut seed::Rng) -> Vec<f64> {
    let mut q = robot::Q_TYPICAL.to_vec();
    q[0] = p.y.atan2(p.x) + rng.gen_range(-0.15..=0.15);
    q[6] += rng.gen_range(-0.4..=0.4);
    q
}

/// Joint waypoints timed by a minimum-jerk profile over their joint- and tray-speed-limited
/// durations; returns the target at any time and the total duration.
struct Timed {
    waypoints: Vec<Vec<f64>>,
    /// Cumulative speed-limited time at each waypoint, seconds.
    cum: Vec<f64>,
    duration_secs: f64,
}

impl Timed {
    fn new(
        chain: &SerialChain,
        waypoints: Vec<Vec<f64>>,
        params: &DemoParams,
        min_secs: f64,
    ) -> Self {
        let mut cum = vec![0.0];
        let mut tray_prev = chain
            .tip_pose(&waypoints[0])
            .map(|p| p.translation.vector)
            .unwrap_or_default();
        for pair in waypoints.windows(2) {
            let dq = pair[0]
                .iter()
                .zip(&pair[1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let tray = chain
                .tip_pose(&pair[1])
                .map(|p| p.translation.vector)
                .unwrap_or(tray_prev);
            let dp = (tray - tray_prev).norm();
            tray_prev = tray;
            let dt = (dq / params.max_joint_speed_rad_s).max(dp / params.max_tray_speed_m_s);
            cum.push(cum.last().copied().unwrap_or(0.0) + dt);
        }
        // A minimum-jerk profile peaks at 1.875 times its mean speed.
        let total = cum.last().copied().unwrap_or(0.0);
        let duration_secs = (1.875 * total).max(min_secs);
        Self {
            waypoints,
            cum,
            duration_secs,
        }
    }

    fn at(&self, t_secs: f64) -> [f64; DOF] {
        let tau = (t_secs / self.duration_secs).clamp(0.0, 1.0);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let total = self.cum.last().copied().unwrap_or(0.0);
        let u = s * total;
        let k = self
            .cum
            .partition_point(|&c| c <= u)
            .clamp(1, self.cum.len().max(2) - 1);
        let mut q = [0.0; DOF];
        if self.waypoints.len() == 1 || total == 0.0 {
            q.copy_from_slice(&self.waypoints[self.waypoints.len() - 1][..DOF]);
            return q;
        }
        let (c0, c1) = (self.cum[k - 1], self.cum[k]);
        let f = if c1 > c0 { (u - c0) / (c1 - c0) } else { 1.0 };
        for (j, qj) in q.iter_mut().enumerate() {
            let a = self.waypoints[k - 1][j];
            let b = self.waypoints[k][j];
            *qj = a + (b - a) * f;
        }
        q
    }
}

/// Targets in time order: (phase, timed segment).
struct Script {
    segments: Vec<(Phase, Timed)>,
    route: Option<Route>,
    clearance_m: f64,
}

fn plan_demonstration(
    planner: &Planner,
    params: &DemoParams,
    rng: &mut seed::Rng,
) -> Result<Script, SimError> {
    let scene = planner.scene;
    let cup = Vector3::from(scene.cup_floor_center_m);
    let obstacle = Vector3::from(scene.obstacle_center_m);
    let half = Vector3::from(scene.obstacle_half_extents_m);
    let mut last_error = None;
    // Draw start, route and via points until the planned path clears the obstacle.
    for _attempt in 0..40 {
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
        let above_z = cup.z + scene.cup_height_m + rng.gen_range(0.10..=0.14);
        let top = obstacle.z + half.z;
        let via: Vec<Vector3<f64>> = match route {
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
        };
        // Pour direction: outwards from the robot, jittered; where the arm cannot tip that
        // way, the demonstrator turns to pour sideways or back. The tray centre sits upstream
        // so that the ball, leaving over the downhill wall, falls near the cup's axis.
        let radial = Vector3::new(cup.x, cup.y, 0.0).normalize();
        let yaw = rng.gen_range(-0.35..=0.35);
        let mut planned = None;
        for turn in [0.0_f64, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0] {
            let pour =
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), yaw + turn.to_radians())
                    * radial;
            let above = Vector3::new(cup.x, cup.y, above_z) - pour * 0.035;
            let mut points = vec![start];
            points.extend(via.iter().copied());
            points.push(above);
            let transit = match planner.cartesian_path(&q0, &points, 0.01) {
                Ok(w) => w,
                Err(e) => {
                    last_error = Some(e);
                    continue;
                }
            };
            match tip_path(planner, params, &transit[transit.len() - 1], above, pour) {
                Ok(tip) => {
                    planned = Some((transit, tip));
                    break;
                }
                Err(e) => last_error = Some(e),
            }
        }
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
        let chain = planner.chain;
        let q_end = tip[tip.len() - 1].clone();
        let segments = vec![
            (Phase::Settle, Timed::new(chain, vec![q0], params, 0.5)),
            (Phase::Transit, Timed::new(chain, transit, params, 1.0)),
            (Phase::Tip, Timed::new(chain, tip, params, 1.2)),
            (Phase::Hold, Timed::new(chain, vec![q_end], params, 1.2)),
        ];
        return Ok(Script {
            segments,
            route: Some(route),
            clearance_m: clearance,
        });
    }
    Err(last_error.unwrap_or(SimError::Planning {
        what: "no demonstration path clears the obstacle in 40 attempts",
    }))
}

fn plan_exploration(
    planner: &Planner,
    params: &DemoParams,
    rng: &mut seed::Rng,
) -> Result<Script, SimError> {
    let scene = planner.scene;
    let cup = Vector3::from(scene.cup_floor_center_m);
    let keep_out = |p: &Vector3<f64>| {
        // Above the cup only with room to spare.
        let dxy = ((p.x - cup.x).powi(2) + (p.y - cup.y).powi(2)).sqrt();
        dxy < scene.cup_inner_radius_m + 0.1 && p.z < cup.z + scene.cup_height_m + 0.08
    };
    let mut last_error = None;
    for _attempt in 0..40 {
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
        let chain = planner.chain;
        let segments = vec![
            (Phase::Settle, Timed::new(chain, vec![q0], params, 0.5)),
            (Phase::Transit, Timed::new(chain, waypoints, params, 1.0)),
        ];
        return Ok(Script {
            segments,
            route: None,
            clearance_m: clearance,
        });
    }
    Err(last_error.unwrap_or(SimError::Planning {
        what: "no exploration path clears the obstacle in 40 attempts",
    }))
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
    let planner = Planner {
        chain: &chain,
        ik: Ik::default(),
        scene: scene_params,
    };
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
    q0.copy_from_slice(&script.segments[0].1.waypoints[0][..DOF]);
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
        let n = (timed.duration_secs / dt).ceil() as u64;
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
