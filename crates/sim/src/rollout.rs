//! Executing the robot MDP in the physics scene: the joint-space regulator of
//! `ilirl_robot::control::lqr` moves the arm from one state (a Gaussian of the joint-space
//! mixture) to the next, and [`rollout`] runs a policy over states until the goal, a move
//! budget or a dropped ball.
//!
//! Part of `ilirl-sim` (layer "edges"): uses ilirl-robot and the core.
//!
//! # Execution
//! The commanded acceleration is held over the control period (default 4 physics steps,
//! 1/60 s: gains from an exact model of what is executed, 4x fewer Riccati iterations than at
//! the 240 Hz physics rate), scaled down as a vector (the direction is kept, so the motion
//! stays on the precision-weighted path) until no joint exceeds
//! [`RolloutParams::max_accel_rad_s2`], and integrated every physics step into a reference
//! (velocity scaled as a vector to [`RolloutParams::speed_fraction`] of the URDF velocity
//! limits, position clamped into the URDF joint limits) that becomes the position-motor
//! targets. The LQR acts on this reference, an ideal double integrator whose state is known
//! exactly; the stiff position motors make the arm follow it (within a few mrad of gravity
//! sag), and arrival is judged on the measured angles.
//!
//! Everything is sequential and uses one [`Scene`]: the same inputs give the same bits; any
//! randomness belongs to the policy closure.

use super::{Scene, SceneParams, SimError};
use ilirl_robot::control::lqr::{Component, JointLqr, LqrParams};
use ilirl_robot::episode::{Phase, Sample};
use ilirl_robot::{DOF, JointLimits, tilt_rad};

/// Tolerance of the measured-angle limit check, rad (the motors overshoot a clamped
/// reference slightly).
const LIMIT_TOLERANCE_RAD: f64 = 1e-3;

fn bad(name: &'static str, value: f64, expected: &'static str) -> Result<(), SimError> {
    Err(SimError::Parameter {
        name,
        value,
        expected,
    })
}

/// Settings of [`rollout`]. Unchecked; [`rollout`] validates them.
#[derive(Debug, Clone, PartialEq)]
pub struct RolloutParams {
    /// Moves before the rollout stops without reaching the goal (default 30); 1..=10000.
    pub max_moves: usize,
    /// A move that has not arrived after this long ends anyway, seconds (default 6); in
    /// (0, 600].
    pub max_secs_per_move: f64,
    /// Arrived: Mahalanobis distance of the measured angles to the target mean below this
    /// (default 2) ...; in (0, 100].
    pub arrive_mahalanobis: f64,
    /// ... and no joint faster than this, rad/s (default 0.05); in (0, 1].
    pub arrive_speed_rad_s: f64,
    /// Record one sample every this many physics steps (default 4: 60 Hz at 240 Hz); 1..=240.
    pub record_every_steps: usize,
    /// Control period in physics steps (default 4: 1/60 s at 240 Hz); 1..=24, and at most
    /// 0.1 s.
    pub control_every_steps: usize,
    /// Acceleration cap of the reference per joint, rad/s^2 (default 2); in (0, 20].
    pub max_accel_rad_s2: f64,
    /// Reference speed cap as a fraction of each joint's URDF velocity limit (2.175 rad/s for
    /// joints 1-4, 2.61 rad/s for 5-7) (default 0.25: 0.54 and 0.65 rad/s, about the
    /// demonstrator's 0.6 rad/s cap); in (0, 1]. Faster tipping throws the ball: rolling out
    /// 5 states along scripted demonstrations into the tipped pose, 0.5 missed the cup in 1 of
    /// 12 runs and 0.3 in 1 of 18, 0.25 in none of 18.
    pub speed_fraction: f64,
    /// Holding the start pose while the ball settles, seconds (default 0.5); in [0, 10].
    pub settle_secs: f64,
    /// Holding still when the policy stays in its state (a self-loop), seconds (default 0.5);
    /// in [0, 10].
    pub self_loop_secs: f64,
    /// Holding the goal pose so the ball can fall into the cup, seconds (default 1.5); in
    /// [0, 10].
    pub goal_hold_secs: f64,
    /// Stop early once the ball has been out of the spoon and not in the cup for
    /// `drop_stop_secs` (default true).
    pub stop_on_drop: bool,
    /// See `stop_on_drop`, seconds (default 1); in (0, 10].
    pub drop_stop_secs: f64,
    /// Regulator weights.
    pub lqr: LqrParams,
}

impl Default for RolloutParams {
    fn default() -> Self {
        Self {
            max_moves: 30,
            max_secs_per_move: 6.0,
            arrive_mahalanobis: 2.0,
            arrive_speed_rad_s: 0.05,
            record_every_steps: 4,
            control_every_steps: 4,
            max_accel_rad_s2: 2.0,
            speed_fraction: 0.25,
            settle_secs: 0.5,
            self_loop_secs: 0.5,
            goal_hold_secs: 1.5,
            stop_on_drop: true,
            drop_stop_secs: 1.0,
            lqr: LqrParams::default(),
        }
    }
}

impl RolloutParams {
    fn check(&self) -> Result<(), SimError> {
        let within = |name, value: f64, lo: f64, lo_open: bool, hi: f64, expected| {
            let above = if lo_open { value > lo } else { value >= lo };
            if value.is_finite() && above && value <= hi {
                Ok(())
            } else {
                bad(name, value, expected)
            }
        };
        if !(1..=10_000).contains(&self.max_moves) {
            bad("max_moves", self.max_moves as f64, "1..=10000")?;
        }
        within(
            "max_secs_per_move",
            self.max_secs_per_move,
            0.0,
            true,
            600.0,
            "in (0, 600] s",
        )?;
        within(
            "arrive_mahalanobis",
            self.arrive_mahalanobis,
            0.0,
            true,
            100.0,
            "in (0, 100]",
        )?;
        within(
            "arrive_speed_rad_s",
            self.arrive_speed_rad_s,
            0.0,
            true,
            1.0,
            "in (0, 1] rad/s",
        )?;
        if !(1..=240).contains(&self.record_every_steps) {
            bad(
                "record_every_steps",
                self.record_every_steps as f64,
                "1..=240",
            )?;
        }
        if !(1..=24).contains(&self.control_every_steps) {
            bad(
                "control_every_steps",
                self.control_every_steps as f64,
                "1..=24 (and a control period of at most 0.1 s)",
            )?;
        }
        within(
            "max_accel_rad_s2",
            self.max_accel_rad_s2,
            0.0,
            true,
            20.0,
            "in (0, 20] rad/s^2",
        )?;
        within(
            "speed_fraction",
            self.speed_fraction,
            0.0,
            true,
            1.0,
            "in (0, 1] of the URDF velocity limits",
        )?;
        for (name, secs) in [
            ("settle_secs", self.settle_secs),
            ("self_loop_secs", self.self_loop_secs),
            ("goal_hold_secs", self.goal_hold_secs),
        ] {
            within(name, secs, 0.0, false, 10.0, "in [0, 10] s")?;
        }
        within(
            "drop_stop_secs",
            self.drop_stop_secs,
            0.0,
            true,
            10.0,
            "in (0, 10] s",
        )?;
        Ok(self.lqr.check()?)
    }
}

/// The outcome of a rollout.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Visited MDP states, the start first, then the state after every move (`moves + 1`
    /// entries): `assign` of the measured angles when the move ended.
    pub states: Vec<usize>,
    /// Recorded samples (phases: settle, transit for moves and self-loops, tip for moves
    /// towards the goal, hold at the goal).
    pub samples: Vec<Sample>,
    /// The rollout ended in the goal state (and held it).
    pub reached_goal: bool,
    /// The ball is inside the cup at the end.
    pub ball_in_cup: bool,
    /// The ball left the spoon at some point and is not in the cup at the end.
    pub ball_dropped: bool,
    /// Moves made (self-loops included).
    pub moves: usize,
    /// Moves that ended at `max_secs_per_move` without arriving.
    pub timed_out_moves: usize,
    /// Largest tray tilt before the first move towards the goal, degrees.
    pub max_transit_tilt_deg: f64,
    /// Every measured joint angle stayed within the URDF limits (1 mrad tolerance).
    pub within_limits: bool,
    /// Simulated duration, seconds.
    pub duration_secs: f64,
}

/// The scene, the reference the motors follow, and the bookkeeping of one rollout.
struct Runner<'a> {
    scene: Scene,
    params: &'a RolloutParams,
    limits: Vec<JointLimits>,
    max_speed_rad_s: [f64; DOF],
    dt_secs: f64,
    ref_q: [f64; DOF],
    ref_v: [f64; DOF],
    steps: u64,
    samples: Vec<Sample>,
    prev_sample_q: [f64; DOF],
    prev_sample_t: f64,
    left_spoon: bool,
    /// Continuous time the ball has been neither in the spoon nor in the cup, seconds.
    lost_secs: f64,
    drop_stop: bool,
    track_tilt: bool,
    max_tilt_deg: f64,
    within_limits: bool,
}

/// How a move ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MoveEnd {
    Arrived,
    TimedOut,
    Dropped,
}

impl Runner<'_> {
    fn period_secs(&self) -> f64 {
        self.dt_secs * self.params.control_every_steps as f64
    }

    /// One control period with the acceleration `u` held (scaled down as a vector to the cap).
    fn control_period(&mut self, u: [f64; DOF], phase: Phase) -> Result<(), SimError> {
        let a_max = self.params.max_accel_rad_s2;
        let mut u = if u.iter().all(|v| v.is_finite()) {
            u
        } else {
            [0.0; DOF]
        };
        let peak = u.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if peak > a_max {
            u.iter_mut().for_each(|v| *v *= a_max / peak);
        }
        for _ in 0..self.params.control_every_steps {
            self.physics_step(&u, phase)?;
        }
        Ok(())
    }

    /// Integrates the reference by one physics step under `u` and steps the scene.
    fn physics_step(&mut self, u: &[f64; DOF], phase: Phase) -> Result<(), SimError> {
        let dt = self.dt_secs;
        let mut v = [0.0; DOF];
        for j in 0..DOF {
            v[j] = self.ref_v[j] + u[j] * dt;
        }
        let over = (0..DOF).fold(0.0_f64, |m, j| m.max(v[j].abs() / self.max_speed_rad_s[j]));
        if over > 1.0 {
            v.iter_mut().for_each(|x| *x /= over);
        }
        let mut q = [0.0; DOF];
        for j in 0..DOF {
            q[j] = self.ref_q[j] + 0.5 * (self.ref_v[j] + v[j]) * dt;
            let (lo, hi) = (self.limits[j].lower_rad, self.limits[j].upper_rad);
            if q[j] < lo || q[j] > hi {
                q[j] = q[j].clamp(lo, hi);
                v[j] = 0.0;
            }
        }
        self.ref_q = q;
        self.ref_v = v;
        self.scene.set_joint_targets(&q)?;
        self.step_and_record(phase);
        Ok(())
    }

    /// Holds the reference still for `secs`.
    fn hold_still(&mut self, secs: f64, phase: Phase) -> Result<(), SimError> {
        self.ref_v = [0.0; DOF];
        let n = (secs / self.dt_secs).round() as u64;
        for _ in 0..n {
            self.physics_step(&[0.0; DOF], phase)?;
            if self.drop_stop {
                break;
            }
        }
        Ok(())
    }

    /// Keeps regulating towards `lqr`'s target for `secs` (no arrival test).
    fn regulate(&mut self, lqr: &JointLqr, secs: f64, phase: Phase) -> Result<(), SimError> {
        let n = (secs / self.period_secs()).round() as u64;
        for _ in 0..n {
            let u = lqr.acceleration(&self.ref_q, &self.ref_v);
            self.control_period(u, phase)?;
        }
        Ok(())
    }

    /// Regulates towards `lqr`'s target until the arm arrives, the time is up or the ball is
    /// lost.
    fn go_to(&mut self, lqr: &JointLqr, phase: Phase) -> Result<MoveEnd, SimError> {
        let period = self.period_secs();
        let n = (self.params.max_secs_per_move / period).ceil() as u64;
        let mut prev = self.scene.joint_positions();
        for _ in 0..n {
            let u = lqr.acceleration(&self.ref_q, &self.ref_v);
            self.control_period(u, phase)?;
            if self.drop_stop {
                return Ok(MoveEnd::Dropped);
            }
            let q = self.scene.joint_positions();
            let speed = (0..DOF).fold(0.0_f64, |m, j| m.max((q[j] - prev[j]).abs() / period));
            prev = q;
            if lqr.mahalanobis(&q) < self.params.arrive_mahalanobis
                && speed < self.params.arrive_speed_rad_s
            {
                return Ok(MoveEnd::Arrived);
            }
        }
        Ok(MoveEnd::TimedOut)
    }

    fn step_and_record(&mut self, phase: Phase) {
        self.scene.step();
        self.steps += 1;
        let q = self.scene.joint_positions();
        self.within_limits &= q.iter().zip(&self.limits).all(|(&v, l)| {
            v >= l.lower_rad - LIMIT_TOLERANCE_RAD && v <= l.upper_rad + LIMIT_TOLERANCE_RAD
        });
        let in_spoon = self.scene.ball_in_spoon();
        self.left_spoon |= !in_spoon;
        if in_spoon || self.scene.ball_in_cup() {
            self.lost_secs = 0.0;
        } else {
            self.lost_secs += self.dt_secs;
            self.drop_stop |=
                self.params.stop_on_drop && self.lost_secs >= self.params.drop_stop_secs;
        }
        let tilt_deg = tilt_rad(&self.scene.spoon_frame()).to_degrees();
        if self.track_tilt {
            self.max_tilt_deg = self.max_tilt_deg.max(tilt_deg);
        }
        if self
            .steps
            .is_multiple_of(self.params.record_every_steps as u64)
        {
            let t = self.steps as f64 * self.dt_secs;
            let mut qdot = [0.0; DOF];
            for j in 0..DOF {
                qdot[j] = (q[j] - self.prev_sample_q[j]) / (t - self.prev_sample_t);
            }
            self.samples.push(Sample {
                t_secs: t,
                q_rad: q,
                qdot_rad_s: qdot,
                ball: self.scene.ball_pose(),
                tilt_deg,
                phase,
            });
            self.prev_sample_q = q;
            self.prev_sample_t = t;
        }
    }
}

/// The regulator of component `index`, computed on first use.
fn cached<'c>(
    cache: &'c mut [Option<JointLqr>],
    components: &[Component],
    index: usize,
    params: &LqrParams,
    period_secs: f64,
) -> Result<&'c JointLqr, SimError> {
    let count = components.len();
    let out_of_range = SimError::StateOutOfRange {
        what: "target state",
        index,
        count,
    };
    let (Some(slot), Some(component)) = (cache.get_mut(index), components.get(index)) else {
        return Err(out_of_range);
    };
    if slot.is_none() {
        *slot = Some(JointLqr::new(component, params, period_secs)?);
    }
    slot.as_ref().ok_or(out_of_range)
}

/// Rolls out `policy` over the MDP whose states are `components`, in a fresh scene built from
/// `scene`, starting at rest at `q_start` with the ball in the tray.
///
/// After `settle_secs` the start state is `assign(q)`; then, until the state is `goal`,
/// `max_moves` moves are made or the ball is lost (`stop_on_drop`), the policy names the next
/// state and the arm moves there (or holds still for `self_loop_secs` on a self-loop); the
/// state after a move is `assign` of the measured angles, which need not be the target. In the
/// goal state the arm keeps regulating to the goal for `goal_hold_secs` so the ball can land.
/// Those endings are reported in [`Rollout`], not errors. Errors: invalid parameters, no
/// components, a non-finite component, `goal`, a policy answer or an `assign` answer out of
/// range, `q_start` outside the joint limits, a Riccati iteration that does not converge.
pub fn rollout(
    scene: &SceneParams,
    components: &[Component],
    assign: &(dyn Fn(&[f64; DOF]) -> usize + Sync),
    policy: &mut dyn FnMut(usize) -> usize,
    goal: usize,
    q_start: [f64; DOF],
    params: &RolloutParams,
) -> Result<Rollout, SimError> {
    params.check()?;
    if components.is_empty() {
        return Err(SimError::NoComponents);
    }
    for (index, c) in components.iter().enumerate() {
        if let Some(field) = c.non_finite_field() {
            return Err(SimError::ComponentNotFinite { index, field });
        }
    }
    let count = components.len();
    let in_range = |what: &'static str, index: usize| {
        if index < count {
            Ok(index)
        } else {
            Err(SimError::StateOutOfRange { what, index, count })
        }
    };
    in_range("goal", goal)?;

    let mut sim = Scene::new(scene)?;
    sim.set_initial_configuration(&q_start)?;
    let limits = sim.chain().limits();
    let mut max_speed_rad_s = [0.0; DOF];
    for (m, l) in max_speed_rad_s.iter_mut().zip(&limits) {
        *m = params.speed_fraction * l.velocity_rad_per_s;
    }
    let dt_secs = sim.dt_secs();
    let q0 = sim.joint_positions();
    let mut run = Runner {
        scene: sim,
        params,
        limits,
        max_speed_rad_s,
        dt_secs,
        ref_q: q_start,
        ref_v: [0.0; DOF],
        steps: 0,
        samples: Vec::new(),
        prev_sample_q: q0,
        prev_sample_t: 0.0,
        left_spoon: false,
        lost_secs: 0.0,
        drop_stop: false,
        track_tilt: true,
        max_tilt_deg: 0.0,
        within_limits: true,
    };
    let period_secs = run.period_secs();
    let mut cache: Vec<Option<JointLqr>> = vec![None; count];

    run.hold_still(params.settle_secs, Phase::Settle)?;
    let mut current = in_range("assign's state", assign(&run.scene.joint_positions()))?;
    let mut states = vec![current];
    let mut moves = 0;
    let mut timed_out_moves = 0;
    let mut reached_goal = false;
    loop {
        if current == goal {
            reached_goal = true;
            run.track_tilt = false;
            let lqr = cached(&mut cache, components, goal, &params.lqr, period_secs)?;
            run.regulate(lqr, params.goal_hold_secs, Phase::Hold)?;
            break;
        }
        if moves == params.max_moves || run.drop_stop {
            break;
        }
        let next = in_range("the policy's next state", policy(current))?;
        if next == current {
            run.hold_still(params.self_loop_secs, Phase::Transit)?;
        } else {
            let phase = if next == goal {
                run.track_tilt = false;
                Phase::Tip
            } else {
                Phase::Transit
            };
            let lqr = cached(&mut cache, components, next, &params.lqr, period_secs)?;
            if run.go_to(lqr, phase)? == MoveEnd::TimedOut {
                timed_out_moves += 1;
            }
        }
        moves += 1;
        current = in_range("assign's state", assign(&run.scene.joint_positions()))?;
        states.push(current);
    }
    let ball_in_cup = run.scene.ball_in_cup();
    Ok(Rollout {
        states,
        samples: run.samples,
        reached_goal,
        ball_in_cup,
        ball_dropped: run.left_spoon && !ball_in_cup,
        moves,
        timed_out_moves,
        max_transit_tilt_deg: run.max_tilt_deg,
        within_limits: run.within_limits,
        duration_secs: run.scene.time_secs(),
    })
}
