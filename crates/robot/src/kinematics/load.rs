//! The chain's loader, in layers as in rapier3d-urdf: [`SerialChain::from_file`] reads the
//! file, [`SerialChain::from_str`] parses the text with urdf-rs, [`SerialChain::from_robot`]
//! builds the chain from an `urdf_rs::Robot` without I/O: each link's parent joint, the path of
//! joints from the root to the tip, and the revolute joints along it with the fixed ones folded
//! in. Errors name the URDF element and, from `from_file`, the file.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{ChainLink, JointLimits, KinematicsError, Revolute, SerialChain};

fn urdf_pose(joint: &str, pose: &urdf_rs::Pose) -> Result<Isometry3<f64>, KinematicsError> {
    let xyz = pose.xyz.0;
    let rpy = pose.rpy.0;
    for (attribute, value) in [("xyz", xyz), ("rpy", rpy)] {
        if value.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NonFiniteOrigin {
                joint: joint.to_string(),
                attribute,
                value,
            });
        }
    }
    // URDF rpy: fixed-axis roll, pitch, yaw, i.e. R = Rz(yaw) Ry(pitch) Rx(roll), which is
    // nalgebra's from_euler_angles convention.
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn joint_type_name(t: &urdf_rs::JointType) -> String {
    format!("{t:?}").to_lowercase()
}

/// Each link's parent joint, once the root, the tip and both links of every joint are known
/// to exist and no link has two parents.
fn parent_joints<'r>(
    robot: &'r urdf_rs::Robot,
    root: &str,
    tip: &str,
) -> Result<BTreeMap<&'r str, &'r urdf_rs::Joint>, KinematicsError> {
    let link_names: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    for (link, needed_by) in [(root, "the chain root"), (tip, "the chain tip")] {
        if !link_names.contains(link) {
            return Err(KinematicsError::MissingLink {
                link: link.to_string(),
                needed_by: needed_by.to_string(),
            });
        }
    }
    let mut parent_joint: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
    for joint in &robot.joints {
        for link in [&joint.parent.link, &joint.child.link] {
            if !link_names.contains(link.as_str()) {
                return Err(KinematicsError::MissingLink {
                    link: link.clone(),
                    needed_by: format!("<joint name=\"{}\">", joint.name),
                });
            }
        }
        if let Some(first) = parent_joint.insert(&joint.child.link, joint) {
            return Err(KinematicsError::TwoParents {
                link: joint.child.link.clone(),
                first: first.name.clone(),
                second: joint.name.clone(),
            });
        }
    }
    Ok(parent_joint)
}

/// The joints from `root` to `tip` in chain order, found by walking up from the tip; a walk
/// longer than `n_joints` (a cycle) or one that ends elsewhere finds no chain.
fn path_from_root<'r>(
    parent_joint: &BTreeMap<&'r str, &'r urdf_rs::Joint>,
    root: &str,
    tip: &str,
    n_joints: usize,
) -> Result<Vec<&'r urdf_rs::Joint>, KinematicsError> {
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut current = tip;
    while current != root {
        let joint = match parent_joint.get(current) {
            Some(j) if path.len() < n_joints => *j,
            _ => {
                return Err(KinematicsError::NoChain {
                    root: root.to_string(),
                    tip: tip.to_string(),
                });
            }
        };
        path.push(joint);
        current = &joint.parent.link;
    }
    path.reverse();
    Ok(path)
}

/// A revolute joint of the chain from its URDF element, at angle 0 at `prev_from_joint_zero`;
/// its axis must be finite and non-zero, its limits finite and ordered with a positive effort.
fn revolute(
    joint: &urdf_rs::Joint,
    prev_from_joint_zero: Isometry3<f64>,
) -> Result<Revolute, KinematicsError> {
    let a = joint.axis.xyz.0;
    let axis = Vector3::new(a[0], a[1], a[2]);
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 1e-9) {
        return Err(KinematicsError::BadAxis {
            joint: joint.name.clone(),
            axis: a,
        });
    }
    let l = &joint.limit;
    if !(l.lower.is_finite()
        && l.upper.is_finite()
        && l.lower <= l.upper
        && l.effort.is_finite()
        && l.effort > 0.0)
    {
        return Err(KinematicsError::BadLimit {
            joint: joint.name.clone(),
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
        });
    }
    Ok(Revolute {
        name: joint.name.clone(),
        prev_from_joint_zero,
        axis: Unit::new_normalize(axis),
        limits: JointLimits {
            lower_rad: l.lower,
            upper_rad: l.upper,
            effort_nm: l.effort,
            velocity_rad_per_s: l.velocity,
        },
    })
}

/// The revolute joints and the links along `path` (the joints from `root` to `tip`): the
/// joints named in `revolute_joints` become [`Revolute`]s, the fixed joints between them are
/// folded into the poses, any other joint is an error.
fn fold_chain(
    path: &[&urdf_rs::Joint],
    root: &str,
    tip: &str,
    revolute_joints: &[&str],
) -> Result<(Vec<Revolute>, Vec<ChainLink>), KinematicsError> {
    let mut joints: Vec<Revolute> = Vec::new();
    let mut links = vec![ChainLink {
        name: root.to_string(),
        after_joint: None,
        joint_from_link: Isometry3::identity(),
    }];
    // Pose of the current link in the frame of the last revolute joint (or root).
    let mut acc = Isometry3::identity();
    for joint in path {
        let origin = urdf_pose(&joint.name, &joint.origin)?;
        let wanted = revolute_joints.contains(&joint.name.as_str());
        match (&joint.joint_type, wanted) {
            (urdf_rs::JointType::Revolute, true) => {
                joints.push(revolute(joint, acc * origin)?);
                acc = Isometry3::identity();
            }
            (other, true) => {
                return Err(KinematicsError::NotRevolute {
                    joint: joint.name.clone(),
                    found: joint_type_name(other),
                });
            }
            (urdf_rs::JointType::Fixed, false) => acc *= origin,
            (other, false) => {
                return Err(KinematicsError::UnexpectedJoint {
                    joint: joint.name.clone(),
                    found: joint_type_name(other),
                    root: root.to_string(),
                    tip: tip.to_string(),
                });
            }
        }
        links.push(ChainLink {
            name: joint.child.link.clone(),
            after_joint: joints.len().checked_sub(1),
            joint_from_link: acc,
        });
    }
    Ok((joints, links))
}

impl SerialChain {
    /// Reads `path` and builds the chain from `root` to `tip` whose movable joints are exactly
    /// `revolute_joints` (in chain order). Errors name the file.
    pub fn from_file(
        path: &Path,
        root: &str,
        tip: &str,
        revolute_joints: &[&str],
    ) -> Result<Self, KinematicsError> {
        let text = std::fs::read_to_string(path).map_err(|source| KinematicsError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_str(&text, root, tip, revolute_joints).map_err(|e| KinematicsError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// Parses URDF text and builds the chain (see [`Self::from_file`]).
    pub fn from_str(
        urdf: &str,
        root: &str,
        tip: &str,
        revolute_joints: &[&str],
    ) -> Result<Self, KinematicsError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| KinematicsError::Parse {
            message: e.to_string(),
        })?;
        Self::from_robot(&robot, root, tip, revolute_joints)
    }

    /// Builds the chain from a parsed URDF, without I/O.
    pub fn from_robot(
        robot: &urdf_rs::Robot,
        root: &str,
        tip: &str,
        revolute_joints: &[&str],
    ) -> Result<Self, KinematicsError> {
        let parent_joint = parent_joints(robot, root, tip)?;
        let path = path_from_root(&parent_joint, root, tip, robot.joints.len())?;
        let on_chain: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();
        let missing = |joint: &str| KinematicsError::MissingJoint {
            joint: joint.to_string(),
            root: root.to_string(),
            tip: tip.to_string(),
            found: on_chain.join(", "),
        };
        if let Some(absent) = revolute_joints.iter().find(|j| !on_chain.contains(j)) {
            return Err(missing(absent));
        }
        let (joints, links) = fold_chain(&path, root, tip, revolute_joints)?;
        // The order of the revolute joints is the chain's order; the caller's list must agree.
        for (got, wanted) in joints.iter().zip(revolute_joints) {
            if got.name != *wanted {
                return Err(missing(wanted));
            }
        }
        Ok(Self {
            root: root.to_string(),
            tip: tip.to_string(),
            joints,
            links,
        })
    }
}
