//! The chain's loader, in layers as in rapier3d-urdf: [`SerialChain::from_file`] reads the
//! file, [`SerialChain::from_str`] parses the text with urdf-rs, [`SerialChain::from_robot`]
//! builds the chain from an `urdf_rs::Robot` without I/O: each link's parent joint, the path of
//! joints from the root to the tip, and the revolute joints along it with the fixed ones folded
//! in. Errors name the URDF element and, from `from_file`, the file.
//!
//! Before building, [`validate`] checks the whole robot (a tree, finite numbers, physical
//! masses and inertias, positive shape sizes), so that what the simulator hands rapier and
//! parry cannot make them panic or simulate nonsense; `from_file` also checks that mesh files
//! exist next to the URDF, and [`check_collision_primitives`] refuses the collision meshes the
//! simulator cannot load.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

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

fn parse(urdf: &str) -> Result<urdf_rs::Robot, KinematicsError> {
    urdf_rs::read_from_string(urdf).map_err(|e| KinematicsError::Parse {
        message: e.to_string(),
    })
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

// ------------------------------------------------------------------------------------------
// Validation of what rapier and parry are handed: numbers, shapes, meshes, the tree.
// ------------------------------------------------------------------------------------------

/// Relative slack on the inertia checks, for tensors rounded to a few digits in the file
/// (a thin plate's izz = ixx + iyy holds only to the printed precision).
const INERTIA_REL_TOL: f64 = 1e-6;

fn element_name(kind: &str, link: &str, name: Option<&String>, index: usize) -> String {
    match name {
        Some(n) => format!("<link name=\"{link}\"> <{kind} name=\"{n}\">"),
        None => format!("<link name=\"{link}\"> <{kind}> #{index}"),
    }
}

/// Largest length a URDF may give (an origin or a shape's size), metres: robots fit in a lab.
/// rapier computes in f32: far larger lengths made its joint-motor clamps panic on NaN
/// (an inertial origin of 1e15 m) and parry's contact search index past its simplex (a box of
/// 1.8e19 m), both found by `ilirl fuzz`.
pub const MAX_LENGTH_M: f64 = 100.0;

/// Largest magnitude of any other number (masses, inertias, limits, dynamics), well inside f32.
pub const MAX_MAGNITUDE: f64 = 1e9;

fn finite(element: &str, field: &str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() && value.abs() > MAX_MAGNITUDE {
        Err(KinematicsError::OutOfRange {
            element: element.to_string(),
            field: field.to_string(),
            value,
            requirement: "at most 1e9 in magnitude",
        })
    } else if value.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::NonFinite {
            element: element.to_string(),
            field: field.to_string(),
            value,
        })
    }
}

fn finite3(element: &str, field: &str, v: &[f64; 3]) -> Result<(), KinematicsError> {
    for (i, &x) in v.iter().enumerate() {
        finite(element, &format!("{field}[{i}]"), x)?;
    }
    Ok(())
}

fn finite_pose(element: &str, pose: &urdf_rs::Pose) -> Result<(), KinematicsError> {
    finite3(element, "origin xyz", &pose.xyz.0)?;
    for (i, &x) in pose.xyz.0.iter().enumerate() {
        if x.abs() > MAX_LENGTH_M {
            return Err(KinematicsError::OutOfRange {
                element: element.to_string(),
                field: format!("origin xyz[{i}]"),
                value: x,
                requirement: "at most 100 m from its frame",
            });
        }
    }
    finite3(element, "origin rpy", &pose.rpy.0)
}

/// Mass > 0 with a physical inertia tensor (positive semi-definite, principal moments
/// satisfying the triangle inequalities), or an all-zero `<inertial>`: a massless frame, which
/// is what urdf-rs gives a link without the element.
fn check_inertial(link: &urdf_rs::Link) -> Result<(), KinematicsError> {
    let element = format!("<link name=\"{}\"> <inertial>", link.name);
    let inertial = &link.inertial;
    finite_pose(&element, &inertial.origin)?;
    let mass = inertial.mass.value;
    finite(&element, "mass value", mass)?;
    let i = &inertial.inertia;
    let inertia = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    for (name, v) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
        .iter()
        .zip(inertia)
    {
        finite(&element, &format!("inertia {name}"), v)?;
    }
    if mass == 0.0 && inertia.iter().all(|&v| v == 0.0) {
        return Ok(());
    }
    if mass <= 0.0 {
        return Err(KinematicsError::BadMass {
            link: link.name.clone(),
            value: mass,
        });
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let mut principal: [f64; 3] = tensor.symmetric_eigenvalues().into();
    principal.sort_by(f64::total_cmp);
    let bad = |problem| KinematicsError::BadInertia {
        link: link.name.clone(),
        inertia,
        principal,
        problem,
    };
    if [i.ixx, i.iyy, i.izz].iter().any(|&d| d < 0.0) {
        return Err(bad("the diagonal moments must be >= 0"));
    }
    let tol = INERTIA_REL_TOL * (i.ixx + i.iyy + i.izz);
    if principal[0] < -tol {
        return Err(bad("the tensor must be positive semi-definite"));
    }
    if principal[0] + principal[1] < principal[2] - tol {
        return Err(bad(
            "the principal moments must satisfy the triangle inequality (the two smaller sum \
             to at least the largest)",
        ));
    }
    Ok(())
}

fn check_geometry(element: &str, geometry: &urdf_rs::Geometry) -> Result<(), KinematicsError> {
    let bad = |shape, field, value, requirement| KinematicsError::BadGeometry {
        element: element.to_string(),
        shape,
        field,
        value,
        requirement,
    };
    let positive = |shape, field, value: f64| {
        if value.is_finite() && value > 0.0 && value <= MAX_LENGTH_M {
            Ok(())
        } else {
            Err(bad(shape, field, value, "finite, > 0 and at most 100 (m)"))
        }
    };
    match geometry {
        urdf_rs::Geometry::Box { size } => {
            for (field, &v) in ["size x", "size y", "size z"].iter().zip(&size.0) {
                positive("box", field, v)?;
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            positive("cylinder", "radius", *radius)?;
            positive("cylinder", "length", *length)?;
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            positive("capsule", "radius", *radius)?;
            if !(length.is_finite() && *length >= 0.0 && *length <= MAX_LENGTH_M) {
                return Err(bad(
                    "capsule",
                    "length",
                    *length,
                    "finite, >= 0 and at most 100 (m)",
                ));
            }
        }
        urdf_rs::Geometry::Sphere { radius } => positive("sphere", "radius", *radius)?,
        urdf_rs::Geometry::Mesh { scale, .. } => {
            if let Some(scale) = scale {
                for (field, &v) in ["scale x", "scale y", "scale z"].iter().zip(&scale.0) {
                    if !(v.is_finite() && v != 0.0) {
                        return Err(bad("mesh", field, v, "finite and non-zero"));
                    }
                }
            }
        }
    }
    Ok(())
}

fn check_link(link: &urdf_rs::Link) -> Result<(), KinematicsError> {
    check_inertial(link)?;
    for (k, v) in link.visual.iter().enumerate() {
        let element = element_name("visual", &link.name, v.name.as_ref(), k);
        finite_pose(&element, &v.origin)?;
        check_geometry(&element, &v.geometry)?;
        if let Some(color) = v.material.as_ref().and_then(|m| m.color.as_ref()) {
            for (c, &x) in color.rgba.0.iter().enumerate() {
                finite(&element, &format!("material color rgba[{c}]"), x)?;
            }
        }
    }
    for (k, c) in link.collision.iter().enumerate() {
        let element = element_name("collision", &link.name, c.name.as_ref(), k);
        finite_pose(&element, &c.origin)?;
        check_geometry(&element, &c.geometry)?;
    }
    Ok(())
}

fn check_joint(joint: &urdf_rs::Joint) -> Result<(), KinematicsError> {
    urdf_pose(&joint.name, &joint.origin)?;
    let element = format!("<joint name=\"{}\">", joint.name);
    // The same bound as every other origin: rapier's f32 world turns 1e20 m into inf.
    finite_pose(&element, &joint.origin)?;
    let a = joint.axis.xyz.0;
    let moves = matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    );
    let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if !norm.is_finite() || (moves && norm <= 1e-9) {
        return Err(KinematicsError::BadAxis {
            joint: joint.name.clone(),
            axis: a,
        });
    }
    let l = &joint.limit;
    for (field, v) in [
        ("limit lower", l.lower),
        ("limit upper", l.upper),
        ("limit effort", l.effort),
        ("limit velocity", l.velocity),
    ] {
        finite(&element, field, v)?;
    }
    let limited = matches!(
        joint.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
    );
    if limited && !(l.lower <= l.upper && l.effort >= 0.0 && l.velocity >= 0.0) {
        return Err(KinematicsError::BadJointLimit {
            joint: joint.name.clone(),
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
        });
    }
    if let Some(d) = &joint.dynamics {
        finite(&element, "dynamics damping", d.damping)?;
        finite(&element, "dynamics friction", d.friction)?;
    }
    if let Some(m) = &joint.mimic {
        for (field, v) in [
            ("mimic multiplier", m.multiplier),
            ("mimic offset", m.offset),
        ] {
            if let Some(v) = v {
                finite(&element, field, v)?;
            }
        }
    }
    if let Some(c) = &joint.calibration {
        for (field, v) in [
            ("calibration rising", c.rising),
            ("calibration falling", c.falling),
        ] {
            if let Some(v) = v {
                finite(&element, field, v)?;
            }
        }
    }
    if let Some(s) = &joint.safety_controller {
        for (field, v) in [
            ("safety_controller soft_lower_limit", s.soft_lower_limit),
            ("safety_controller soft_upper_limit", s.soft_upper_limit),
            ("safety_controller k_position", s.k_position),
            ("safety_controller k_velocity", s.k_velocity),
        ] {
            finite(&element, field, v)?;
        }
    }
    Ok(())
}

/// Unique names, every joint's links declared, one parent per link, exactly one root, and
/// every link reachable from it (no loop).
fn check_tree(robot: &urdf_rs::Robot) -> Result<(), KinematicsError> {
    let mut links: BTreeSet<&str> = BTreeSet::new();
    for link in &robot.links {
        if !links.insert(&link.name) {
            return Err(KinematicsError::DuplicateName {
                what: "link",
                name: link.name.clone(),
            });
        }
    }
    let mut joints: BTreeSet<&str> = BTreeSet::new();
    let mut parent_of: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
    let mut children: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for joint in &robot.joints {
        if !joints.insert(&joint.name) {
            return Err(KinematicsError::DuplicateName {
                what: "joint",
                name: joint.name.clone(),
            });
        }
        for link in [&joint.parent.link, &joint.child.link] {
            if !links.contains(link.as_str()) {
                return Err(KinematicsError::MissingLink {
                    link: link.clone(),
                    needed_by: format!("<joint name=\"{}\">", joint.name),
                });
            }
        }
        if let Some(first) = parent_of.insert(&joint.child.link, joint) {
            return Err(KinematicsError::TwoParents {
                link: joint.child.link.clone(),
                first: first.name.clone(),
                second: joint.name.clone(),
            });
        }
        children
            .entry(joint.parent.link.as_str())
            .or_default()
            .push(&joint.child.link);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_of.contains_key(l))
        .collect();
    if roots.len() > 1 {
        return Err(KinematicsError::Roots {
            roots: roots.iter().map(|r| (*r).to_string()).collect(),
        });
    }
    // Walk down from the root; a link never reached lies on, or hangs below, a loop.
    let mut reached: BTreeSet<&str> = BTreeSet::new();
    let mut stack: Vec<&str> = roots.clone();
    while let Some(link) = stack.pop() {
        if reached.insert(link) {
            stack.extend(children.get(link).into_iter().flatten().copied());
        }
    }
    if let Some(start) = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .find(|l| !reached.contains(l))
    {
        // Every unreached link has a parent; following parents must revisit a link.
        let mut path: Vec<&str> = vec![start];
        let mut current = start;
        while let Some(joint) = parent_of.get(current) {
            current = &joint.parent.link;
            if let Some(at) = path.iter().position(|l| *l == current) {
                let mut cycle: Vec<String> =
                    path[at..].iter().rev().map(|l| l.to_string()).collect();
                cycle.push(current.to_string());
                return Err(KinematicsError::Cycle { links: cycle });
            }
            path.push(current);
        }
        // Unreachable otherwise (a parentless link would be a root); report the walk.
        return Err(KinematicsError::Cycle {
            links: path.iter().map(|l| l.to_string()).collect(),
        });
    }
    Ok(())
}

/// Checks a parsed URDF before anything is built from it, so that rapier and parry are only
/// handed what they can simulate: the links and joints form a tree (unique names, every joint's
/// links declared, one parent per link, one root, no loop); every number is finite; a link's
/// mass is > 0 with a physical inertia tensor (positive semi-definite, principal moments
/// satisfying the triangle inequalities) unless its `<inertial>` is all zero (a massless
/// frame); geometry dimensions are > 0; moving joints have a non-zero axis and ordered limits.
/// No I/O: [`SerialChain::from_file`] also checks that the mesh files exist. Errors name the
/// element, the field and the value.
pub fn validate(robot: &urdf_rs::Robot) -> Result<(), KinematicsError> {
    check_tree(robot)?;
    for link in &robot.links {
        check_link(link)?;
    }
    for joint in &robot.joints {
        check_joint(joint)?;
    }
    Ok(())
}

/// Every `<mesh>` of every visual and collision, with the element naming it.
fn meshes(robot: &urdf_rs::Robot) -> Vec<(String, &str, bool)> {
    let mut out = Vec::new();
    for link in &robot.links {
        for (k, v) in link.visual.iter().enumerate() {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &v.geometry {
                out.push((
                    element_name("visual", &link.name, v.name.as_ref(), k),
                    filename.as_str(),
                    false,
                ));
            }
        }
        for (k, c) in link.collision.iter().enumerate() {
            if let urdf_rs::Geometry::Mesh { filename, .. } = &c.geometry {
                out.push((
                    element_name("collision", &link.name, c.name.as_ref(), k),
                    filename.as_str(),
                    true,
                ));
            }
        }
    }
    out
}

/// Every mesh file the URDF names exists: a plain path (relative to `urdf_dir`, the URDF
/// file's directory) or a `file://` URI; `package://` URIs are refused, as nothing here
/// resolves ROS packages.
fn check_mesh_files(robot: &urdf_rs::Robot, urdf_dir: &Path) -> Result<(), KinematicsError> {
    for (element, filename, _) in meshes(robot) {
        let bad = |problem: String| KinematicsError::BadMesh {
            element: element.clone(),
            filename: filename.to_string(),
            problem,
        };
        if filename.starts_with("package://") {
            return Err(bad(
                "package:// URIs are not resolved; give a path relative to the URDF file"
                    .to_string(),
            ));
        }
        let path = urdf_dir.join(filename.strip_prefix("file://").unwrap_or(filename));
        if !path.is_file() {
            return Err(bad(format!("no such file: {}", path.display())));
        }
    }
    Ok(())
}

/// Every collision shape is a primitive: the simulator's rapier3d-urdf is built without mesh
/// support and would silently drop a collision mesh.
pub fn check_collision_primitives(robot: &urdf_rs::Robot) -> Result<(), KinematicsError> {
    match meshes(robot)
        .into_iter()
        .find(|(_, _, collision)| *collision)
    {
        Some((element, filename, _)) => Err(KinematicsError::BadMesh {
            element,
            filename: filename.to_string(),
            problem: "the simulator cannot load collision meshes; use box, cylinder, capsule \
                      or sphere shapes"
                .to_string(),
        }),
        None => Ok(()),
    }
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
        let in_file = |e| KinematicsError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        };
        let robot = parse(&text).map_err(in_file)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_robot(&robot, root, tip, revolute_joints)
            .and_then(|chain| check_mesh_files(&robot, dir).map(|()| chain))
            .map_err(in_file)
    }

    /// Parses URDF text and builds the chain (see [`Self::from_file`]).
    pub fn from_str(
        urdf: &str,
        root: &str,
        tip: &str,
        revolute_joints: &[&str],
    ) -> Result<Self, KinematicsError> {
        Self::from_robot(&parse(urdf)?, root, tip, revolute_joints)
    }

    /// Builds the chain from a parsed URDF, without I/O, after [`validate`] has checked the
    /// whole robot.
    pub fn from_robot(
        robot: &urdf_rs::Robot,
        root: &str,
        tip: &str,
        revolute_joints: &[&str],
    ) -> Result<Self, KinematicsError> {
        validate(robot)?;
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
