//! What a recording holds, as plain data: the samples of an episode (measured joint angles,
//! the ball's pose, the tray tilt, the script's phase), whole episodes with their outcomes, a
//! session of them and its outcome counts. The simulator (`ilirl-sim`) fills them in; the
//! recordings (`ilirl-record`) and the pipelines read them.
//!
//! Must not import: rapier, rerun, any crate above ilirl-robot.

use nalgebra::Isometry3;

use crate::DOF;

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

/// One recorded sample (the recording rate is
/// [`DemoParams::record_every_steps`](crate::control::plan::DemoParams::record_every_steps)).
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
