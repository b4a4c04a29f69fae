//! ilirl-robot: the robot model. The Panda with its spoon as a kinematic model: the URDF
//! `urdf/panda_spoon.urdf` read into a serial chain (`kinematics`), forward kinematics of every
//! link and the "spoon horizontal" inverse kinematics of the tray frame; joint space
//! discretised into an MDP's states by a Gaussian mixture (`discretise`); what the robot is
//! commanded to do (`control`: the LQR, the demonstrator's plans and their timing); and the
//! plain data the simulator and the recordings share: the cup and obstacle (`workspace`), the
//! recorded episodes (`episode`).
//!
//! Layer "models": uses ilirl-core, linfa, nalgebra, rand and urdf-rs; never rapier or rerun.
//! The only file access is `SerialChain::from_file`.

pub mod control;
pub mod discretise;
pub mod episode;
pub mod kinematics;
pub mod workspace;

pub use kinematics::{
    Ik, IkParams, JointLimitError, JointLimits, KinematicsError, SerialChain, tilt_rad,
};
pub use workspace::Workspace;

/// Number of arm joints.
pub const DOF: usize = 7;

/// The arm's revolute joints in chain order.
pub const PANDA_JOINTS: [&str; DOF] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// The base link, fixed to the world.
pub const BASE_LINK: &str = "panda_link0";
/// Franka's flange frame.
pub const FLANGE_LINK: &str = "panda_link8";
/// Frame-only link at the centre of the tray floor; its z axis is the tray's up normal.
pub const BOWL_FRAME: &str = "spoon_bowl_center";

/// The URDF text, embedded at compile time so that library users need no data files.
pub const PANDA_SPOON_URDF: &str = include_str!("../../../urdf/panda_spoon.urdf");

/// Path of the URDF in the source tree (for loaders that want a file, and for tests).
pub const PANDA_SPOON_URDF_PATH: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/panda_spoon.urdf");

/// A typical configuration with the spoon horizontal in front of the robot, radians.
pub const Q_TYPICAL: [f64; DOF] = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785];

/// The chain from `panda_link0` to `spoon_bowl_center` through `panda_joint1..7` in `urdf`.
pub fn panda_chain_from_str(urdf: &str) -> Result<SerialChain, KinematicsError> {
    SerialChain::from_str(urdf, BASE_LINK, BOWL_FRAME, &PANDA_JOINTS)
}

/// The chain of the embedded URDF.
pub fn panda_chain() -> Result<SerialChain, KinematicsError> {
    panda_chain_from_str(PANDA_SPOON_URDF)
}
