//! Minimum-jerk timing of joint waypoints: each step between waypoints gets the time its
//! largest joint change and its tray displacement need under speed caps, and a quintic
//! minimum-jerk profile runs over the whole path (it peaks at 1.875 times its mean speed, so
//! the duration is stretched by that factor). Pure computation on the kinematic chain.
//!
//! Must not import: rapier, rerun, any crate above ilirl-robot.

use crate::{DOF, SerialChain};

/// Speed caps of a timed motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedCaps {
    /// Largest joint speed, rad/s.
    pub joint_rad_s: f64,
    /// Largest tray (tip frame) speed, m/s.
    pub tray_m_s: f64,
}

/// Joint waypoints timed by a minimum-jerk profile over their joint- and tray-speed-limited
/// durations; returns the target at any time and the total duration.
#[derive(Debug, Clone)]
pub struct Timed {
    waypoints: Vec<Vec<f64>>,
    /// Cumulative speed-limited time at each waypoint, seconds.
    cum: Vec<f64>,
    duration_secs: f64,
}

impl Timed {
    /// Times `waypoints` (joint angles, radians; at least one: the planner's paths always
    /// start at their first configuration) under `caps`, lasting at least `min_secs`.
    pub(crate) fn new(
        chain: &SerialChain,
        waypoints: Vec<Vec<f64>>,
        caps: SpeedCaps,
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
            let dt = (dq / caps.joint_rad_s).max(dp / caps.tray_m_s);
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

    /// The joint waypoints, radians (the first is where the segment starts).
    pub fn waypoints(&self) -> &[Vec<f64>] {
        &self.waypoints
    }

    /// How long the segment lasts, seconds.
    pub fn duration_secs(&self) -> f64 {
        self.duration_secs
    }

    /// The joint target at `t_secs` since the segment began (held at the ends), radians.
    pub fn at(&self, t_secs: f64) -> [f64; DOF] {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_runs_from_the_first_waypoint_to_the_last_under_the_caps() {
        let chain = crate::panda_chain().unwrap();
        let a = crate::Q_TYPICAL.to_vec();
        let mut b = a.clone();
        b[0] += 0.3;
        let caps = SpeedCaps {
            joint_rad_s: 0.6,
            tray_m_s: 0.25,
        };
        let timed = Timed::new(&chain, vec![a.clone(), b.clone()], caps, 0.1);
        // 0.3 rad at 0.6 rad/s mean speed, stretched for the profile's peak (or longer if
        // the tray speed binds).
        let d = timed.duration_secs();
        assert!(d >= 1.875 * 0.5 - 1e-12, "{d}");
        let close =
            |q: [f64; crate::DOF], r: &[f64]| q.iter().zip(r).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(close(timed.at(0.0), &a));
        assert!(close(timed.at(d), &b));
        assert!(close(timed.at(2.0 * d), &b), "held after the end");
        // The profile is symmetric: halfway in time is halfway along.
        assert!((timed.at(0.5 * d)[0] - (a[0] + 0.15)).abs() < 1e-12);
        // One waypoint: held for the minimum time.
        let hold = Timed::new(&chain, vec![a.clone()], caps, 0.5);
        assert_eq!(hold.duration_secs(), 0.5);
        assert!(close(hold.at(0.3), &a));
    }
}
