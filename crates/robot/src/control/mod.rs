//! Control, not physics: what the robot is commanded to do, computed without a simulator.
//! The joint-space LQR towards a target Gaussian (`lqr`), the scripted demonstrator's
//! Cartesian plans through the IK (`plan`) and their minimum-jerk timing (`timing`). The
//! simulator (`ilirl-sim`) only executes these commands in rapier.

pub mod lqr;
pub mod plan;
pub mod timing;

pub use lqr::{Component, ControlError, JointLqr, LqrParams};
pub use plan::{DemoParams, PlanError, Planner, Script, plan_demonstration, plan_exploration};
pub use timing::{SpeedCaps, Timed};
