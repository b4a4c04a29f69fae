//! Control, not physics: what the robot is commanded to do, computed without a simulator.
//! The joint-space LQR towards a target Gaussian (`lqr`). The simulator (`ilirl-sim`) only
//! executes these commands in rapier.

pub mod lqr;

pub use lqr::{Component, ControlError, JointLqr, LqrParams};
