//! The scene's settings, unchecked, and their validation: time step and solver, the ball, the
//! cup and the obstacle (whose geometry the planner and the recordings get as a plain
//! [`Workspace`]), the arm's motor gains.
//!
//! Part of `ilirl-sim`; no rapier here.

use ilirl_robot::{DOF, Workspace};

use super::SimError;

/// Unchecked scene settings; [`Scene::new`](crate::Scene::new) validates them.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneParams {
    /// Fixed physics time step, seconds (default 1/240); in (0, 0.02].
    pub dt_secs: f64,
    /// rapier solver iterations per step (default 8); 1..=64.
    pub solver_iterations: usize,
    /// Ball radius, metres (default 0.02); in [0.005, 0.028] so it fits the 58 mm tray.
    pub ball_radius_m: f64,
    /// Ball mass, kg (default 0.05); in (0, 1].
    pub ball_mass_kg: f64,
    /// Ball friction coefficient (default 0.6); in [0, 2].
    pub ball_friction: f64,
    /// Ball restitution (default 0.05); in [0, 1].
    pub ball_restitution: f64,
    /// Centre of the cup's floor (its inside bottom) in the world, metres
    /// (default (0.45, -0.45, 0)); 0.2..=1.0 m from the base axis, z in [0, 0.5].
    pub cup_floor_center_m: [f64; 3],
    /// Cup inner radius, metres (default 0.06); in (ball radius, 0.2].
    pub cup_inner_radius_m: f64,
    /// Cup wall height above its floor, metres (default 0.08); in (0, 0.3].
    pub cup_height_m: f64,
    /// Centre of the obstacle box, metres (default (0.55, -0.2, 0.15)); 0.2..=1.0 m from the
    /// base axis, z in [0, 1].
    pub obstacle_center_m: [f64; 3],
    /// Half extents of the obstacle box, metres (default (0.05, 0.05, 0.15)); each in (0, 0.3].
    pub obstacle_half_extents_m: [f64; 3],
    /// Motor stiffness per joint, N m/rad (default 6000 for joints 1-4, 1000 for 5-7).
    pub stiffness_nm_per_rad: [f64; DOF],
    /// Motor damping per joint, N m s/rad (default 300 for joints 1-4, 30 for 5-7).
    pub damping_nms_per_rad: [f64; DOF],
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            dt_secs: 1.0 / 240.0,
            solver_iterations: 8,
            ball_radius_m: 0.02,
            ball_mass_kg: 0.05,
            ball_friction: 0.6,
            ball_restitution: 0.05,
            cup_floor_center_m: [0.45, -0.45, 0.0],
            cup_inner_radius_m: 0.06,
            cup_height_m: 0.08,
            obstacle_center_m: [0.55, -0.2, 0.15],
            obstacle_half_extents_m: [0.05, 0.05, 0.15],
            stiffness_nm_per_rad: [6000.0, 6000.0, 6000.0, 6000.0, 1000.0, 1000.0, 1000.0],
            damping_nms_per_rad: [300.0, 300.0, 300.0, 300.0, 30.0, 30.0, 30.0],
        }
    }
}

fn in_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    lo_open: bool,
    expected: &'static str,
) -> Result<(), SimError> {
    let above = if lo_open { value > lo } else { value >= lo };
    if value.is_finite() && above && value <= hi {
        Ok(())
    } else {
        Err(SimError::Parameter {
            name,
            value,
            expected,
        })
    }
}

fn check_place(name: &'static str, p: [f64; 3], z_max: f64) -> Result<(), SimError> {
    let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let expected = "finite, 0.2..=1.0 m from the robot base axis, z from 0 up to the limit";
    if p.iter().all(|v| v.is_finite()) && (0.2..=1.0).contains(&r) && (0.0..=z_max).contains(&p[2])
    {
        Ok(())
    } else {
        Err(SimError::Position {
            name,
            value: p,
            expected,
        })
    }
}

impl SceneParams {
    /// The cup and the obstacle as plain geometry, for the planner and the recordings.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            cup_floor_center_m: self.cup_floor_center_m,
            cup_inner_radius_m: self.cup_inner_radius_m,
            cup_height_m: self.cup_height_m,
            obstacle_center_m: self.obstacle_center_m,
            obstacle_half_extents_m: self.obstacle_half_extents_m,
        }
    }

    /// Checks every field against its range (named in the error).
    pub(crate) fn check(&self) -> Result<(), SimError> {
        in_range("dt_secs", self.dt_secs, 0.0, 0.02, true, "in (0, 0.02] s")?;
        in_range(
            "solver_iterations",
            self.solver_iterations as f64,
            1.0,
            64.0,
            false,
            "1..=64",
        )?;
        in_range(
            "ball_radius_m",
            self.ball_radius_m,
            0.005,
            0.028,
            false,
            "in [0.005, 0.028] m (the tray is 58 mm wide inside)",
        )?;
        in_range(
            "ball_mass_kg",
            self.ball_mass_kg,
            0.0,
            1.0,
            true,
            "in (0, 1] kg",
        )?;
        in_range(
            "ball_friction",
            self.ball_friction,
            0.0,
            2.0,
            false,
            "in [0, 2]",
        )?;
        in_range(
            "ball_restitution",
            self.ball_restitution,
            0.0,
            1.0,
            false,
            "in [0, 1]",
        )?;
        check_place("cup_floor_center_m", self.cup_floor_center_m, 0.5)?;
        in_range(
            "cup_inner_radius_m",
            self.cup_inner_radius_m,
            0.0,
            0.2,
            true,
            "in (ball radius, 0.2] m",
        )?;
        if self.cup_inner_radius_m <= self.ball_radius_m {
            return Err(SimError::Parameter {
                name: "cup_inner_radius_m",
                value: self.cup_inner_radius_m,
                expected: "larger than the ball radius",
            });
        }
        in_range(
            "cup_height_m",
            self.cup_height_m,
            0.0,
            0.3,
            true,
            "in (0, 0.3] m",
        )?;
        check_place("obstacle_center_m", self.obstacle_center_m, 1.0)?;
        for h in self.obstacle_half_extents_m {
            in_range(
                "obstacle_half_extents_m",
                h,
                0.0,
                0.3,
                true,
                "each in (0, 0.3] m",
            )?;
        }
        for k in self.stiffness_nm_per_rad {
            in_range(
                "stiffness_nm_per_rad",
                k,
                0.0,
                1e6,
                true,
                "each in (0, 1e6] N m/rad",
            )?;
        }
        for d in self.damping_nms_per_rad {
            in_range(
                "damping_nms_per_rad",
                d,
                0.0,
                1e5,
                false,
                "each in [0, 1e5] N m s/rad",
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_are_validated() {
        let bad = SceneParams {
            ball_radius_m: 0.04,
            ..SceneParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(SimError::Parameter {
                name: "ball_radius_m",
                ..
            })
        ));
        let bad = SceneParams {
            dt_secs: 0.0,
            ..SceneParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(SimError::Parameter {
                name: "dt_secs",
                ..
            })
        ));
        let bad = SceneParams {
            cup_floor_center_m: [3.0, 0.0, 0.0],
            ..SceneParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(SimError::Position {
                name: "cup_floor_center_m",
                ..
            })
        ));
        assert!(SceneParams::default().check().is_ok());
    }
}
