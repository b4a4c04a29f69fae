//! A serial kinematic chain read from a URDF: forward kinematics of every link on it and
//! damped-least-squares inverse kinematics of its tip with the "spoon horizontal" task.
//!
//! Loading (`load`) is layered as in rapier3d-urdf: [`SerialChain::from_file`] reads the file,
//! [`SerialChain::from_str`] parses the text with urdf-rs, [`SerialChain::from_robot`] builds
//! the chain from an `urdf_rs::Robot` without any I/O. Errors name the URDF element and, from
//! `from_file`, the file.
//!
//! Must not import: rapier, rerun, `io`, `sim`, `experiment`, `cli`.

mod load;

pub use load::{check_collision_primitives, validate};

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Unit, UnitQuaternion, Vector3};

/// A joint angle outside the URDF `<limit>` of its joint.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("joint {joint} at {position} rad is outside its limits [{min}, {max}] rad")]
pub struct JointLimitError {
    pub joint: String,
    pub position: f64,
    pub min: f64,
    pub max: f64,
}

/// Everything that can go wrong loading a chain, evaluating it or solving IK.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    #[error("cannot read URDF file {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("URDF file {path}: {source}")]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<KinematicsError>,
    },
    #[error("not a valid URDF document: {message}")]
    Parse { message: String },
    #[error("the URDF has no <link name=\"{link}\"> (needed by {needed_by})")]
    MissingLink { link: String, needed_by: String },
    #[error(
        "the URDF has no <joint name=\"{joint}\"> on the chain from {root} to {tip} \
         (joints on the chain: {found})"
    )]
    MissingJoint {
        joint: String,
        root: String,
        tip: String,
        found: String,
    },
    #[error("<link name=\"{link}\"> is the child of more than one <joint> ({first}, {second})")]
    TwoParents {
        link: String,
        first: String,
        second: String,
    },
    #[error(
        "no chain of <joint> elements leads from <link name=\"{root}\"> to <link name=\"{tip}\">"
    )]
    NoChain { root: String, tip: String },
    #[error("<joint name=\"{joint}\"> has type=\"{found}\" where a revolute joint is expected")]
    NotRevolute { joint: String, found: String },
    #[error(
        "<joint name=\"{joint}\"> of type=\"{found}\" lies on the chain from {root} to {tip}; \
         only the named revolute joints and fixed joints may (hint: make it fixed or list it)"
    )]
    UnexpectedJoint {
        joint: String,
        found: String,
        root: String,
        tip: String,
    },
    #[error("<joint name=\"{joint}\"> <origin {attribute}=\"{value:?}\"> is not finite")]
    NonFiniteOrigin {
        joint: String,
        attribute: &'static str,
        value: [f64; 3],
    },
    #[error("<joint name=\"{joint}\"> <axis xyz=\"{axis:?}\"> must be finite and non-zero")]
    BadAxis { joint: String, axis: [f64; 3] },
    #[error(
        "<joint name=\"{joint}\"> <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"{effort}\"> \
         needs finite lower <= upper and effort > 0"
    )]
    BadLimit {
        joint: String,
        lower: f64,
        upper: f64,
        effort: f64,
    },
    #[error("{element} {field}=\"{value}\" is out of range: {requirement}")]
    OutOfRange {
        /// The URDF element, e.g. `<link name="panda_link3"> <inertial>`.
        element: String,
        /// The attribute, e.g. `origin xyz[1]`.
        field: String,
        value: f64,
        requirement: &'static str,
    },
    #[error("{element} {field}=\"{value}\" is not finite")]
    NonFinite {
        /// The URDF element, e.g. `<link name="panda_link3"> <inertial>`.
        element: String,
        /// The attribute, e.g. `mass` or `origin xyz[1]`.
        field: String,
        value: f64,
    },
    #[error(
        "<link name=\"{link}\"> <mass value=\"{value}\">: the mass must be > 0 (kg); only a \
         link without <inertial> (mass and inertia all zero) is a massless frame"
    )]
    BadMass { link: String, value: f64 },
    #[error(
        "<link name=\"{link}\"> <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" \
         izz=\"{}\">: {problem} (principal moments {principal:?} kg m^2)",
        inertia[0], inertia[1], inertia[2], inertia[3], inertia[4], inertia[5]
    )]
    BadInertia {
        link: String,
        /// ixx, ixy, ixz, iyy, iyz, izz (kg m^2).
        inertia: [f64; 6],
        /// Eigenvalues of the tensor, ascending.
        principal: [f64; 3],
        problem: &'static str,
    },
    #[error("{element} <{shape} {field}=\"{value}\">: must be {requirement}")]
    BadGeometry {
        /// The `<visual>` or `<collision>` element and its link.
        element: String,
        shape: &'static str,
        field: &'static str,
        value: f64,
        requirement: &'static str,
    },
    #[error("{element} <mesh filename=\"{filename}\">: {problem}")]
    BadMesh {
        element: String,
        filename: String,
        problem: String,
    },
    #[error(
        "<joint name=\"{joint}\"> <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"{effort}\" \
         velocity=\"{velocity}\">: needs lower <= upper and effort, velocity >= 0"
    )]
    BadJointLimit {
        joint: String,
        lower: f64,
        upper: f64,
        effort: f64,
        velocity: f64,
    },
    #[error("two <{what}> elements are named \"{name}\"; names must be unique")]
    DuplicateName { what: &'static str, name: String },
    #[error(
        "the joints form a loop through links {}: a URDF must be a tree (one parent per link, \
         one root)",
        links.join(" -> ")
    )]
    Cycle { links: Vec<String> },
    #[error(
        "the URDF has {} root links ({}): a URDF must be a tree with exactly one link that is \
         no joint's child",
        roots.len(),
        roots.join(", ")
    )]
    Roots { roots: Vec<String> },
    #[error("link {link} is not on the chain from {root} to {tip}")]
    LinkNotOnChain {
        link: String,
        root: String,
        tip: String,
    },
    #[error("expected {expected} joint angles, got {got}")]
    WrongDof { expected: usize, got: usize },
    #[error("joint angle of {joint} is not finite: {value}")]
    NonFiniteAngle { joint: String, value: f64 },
    #[error(transparent)]
    JointLimit(#[from] JointLimitError),
    #[error("IK target position {target:?} is not finite")]
    NonFiniteTarget { target: [f64; 3] },
    #[error("IK tray normal {normal:?} must be finite and non-zero")]
    BadNormal { normal: [f64; 3] },
    #[error("IK parameter {name} = {value} is out of range: expected {expected}")]
    IkParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(
        "IK did not converge in {iterations} iterations: position error {position_error_m:.2e} m, \
         tilt {tilt_deg:.3} deg (the target may be out of reach with the spoon horizontal; \
         try another seed configuration)"
    )]
    IkNotConverged {
        iterations: usize,
        position_error_m: f64,
        tilt_deg: f64,
    },
}

/// Position, torque and speed limits of one revolute joint, as in its URDF `<limit>`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    pub lower_rad: f64,
    pub upper_rad: f64,
    pub effort_nm: f64,
    pub velocity_rad_per_s: f64,
}

impl JointLimits {
    pub fn middle_rad(&self) -> f64 {
        0.5 * (self.lower_rad + self.upper_rad)
    }

    pub fn contains(&self, q_rad: f64) -> bool {
        (self.lower_rad..=self.upper_rad).contains(&q_rad)
    }
}

#[derive(Debug, Clone)]
struct Revolute {
    name: String,
    /// Pose of this joint's frame at angle 0 in the frame of the previous revolute joint
    /// (or of the root link for the first one): fixed joints in between are folded in.
    prev_from_joint_zero: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    limits: JointLimits,
}

#[derive(Debug, Clone)]
struct ChainLink {
    name: String,
    /// Index of the last revolute joint before this link, `None` for links rigid with the root.
    after_joint: Option<usize>,
    joint_from_link: Isometry3<f64>,
}

/// A serial chain of revolute joints (fixed joints folded in) from a root link to a tip link.
#[derive(Debug, Clone)]
pub struct SerialChain {
    root: String,
    tip: String,
    joints: Vec<Revolute>,
    links: Vec<ChainLink>,
}

impl SerialChain {
    /// Number of revolute joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    pub fn root(&self) -> &str {
        &self.root
    }

    pub fn tip(&self) -> &str {
        &self.tip
    }

    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// Names of the links on the chain, root first.
    pub fn link_names(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// The URDF limits of every revolute joint, in chain order.
    pub fn limits(&self) -> Vec<JointLimits> {
        self.joints.iter().map(|j| j.limits).collect()
    }

    fn check_angles(&self, q_rad: &[f64]) -> Result<(), KinematicsError> {
        if q_rad.len() != self.dof() {
            return Err(KinematicsError::WrongDof {
                expected: self.dof(),
                got: q_rad.len(),
            });
        }
        for (j, &q) in self.joints.iter().zip(q_rad) {
            if !q.is_finite() {
                return Err(KinematicsError::NonFiniteAngle {
                    joint: j.name.clone(),
                    value: q,
                });
            }
        }
        Ok(())
    }

    /// `Err(JointLimitError)` for the first joint outside its limits.
    pub fn check_limits(&self, q_rad: &[f64]) -> Result<(), KinematicsError> {
        self.check_angles(q_rad)?;
        for (j, &q) in self.joints.iter().zip(q_rad) {
            if !j.limits.contains(q) {
                return Err(JointLimitError {
                    joint: j.name.clone(),
                    position: q,
                    min: j.limits.lower_rad,
                    max: j.limits.upper_rad,
                }
                .into());
            }
        }
        Ok(())
    }

    /// `root_from_joint` frames of every revolute joint (after its rotation).
    fn joint_frames(&self, q_rad: &[f64]) -> Vec<Isometry3<f64>> {
        let mut frames = Vec::with_capacity(self.joints.len());
        let mut prev = Isometry3::identity();
        for (j, &q) in self.joints.iter().zip(q_rad) {
            let rot = UnitQuaternion::from_axis_angle(&j.axis, q);
            prev = prev * j.prev_from_joint_zero * rot;
            frames.push(prev);
        }
        frames
    }

    fn link_pose_from_frames(&self, frames: &[Isometry3<f64>], link: &ChainLink) -> Isometry3<f64> {
        match link.after_joint.and_then(|k| frames.get(k)) {
            Some(frame) => frame * link.joint_from_link,
            None => link.joint_from_link,
        }
    }

    /// `root_from_link`: the pose of `link` in the root link's frame at joint angles `q_rad`
    /// (limits are not checked here; see [`Self::check_limits`]).
    pub fn link_pose(&self, link: &str, q_rad: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check_angles(q_rad)?;
        let Some(l) = self.links.iter().find(|l| l.name == link) else {
            return Err(KinematicsError::LinkNotOnChain {
                link: link.to_string(),
                root: self.root.clone(),
                tip: self.tip.clone(),
            });
        };
        let frames = self.joint_frames(q_rad);
        Ok(self.link_pose_from_frames(&frames, l))
    }

    /// `root_from_tip` at `q_rad`.
    pub fn tip_pose(&self, q_rad: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.link_pose(&self.tip.clone(), q_rad)
    }

    /// Tip pose and the geometric Jacobian (6 x dof: rows 0..3 linear velocity of the tip
    /// origin, rows 3..6 angular velocity, both in the root frame); the angles are checked.
    pub fn tip_jacobian(
        &self,
        q_rad: &[f64],
    ) -> Result<(Isometry3<f64>, DMatrix<f64>), KinematicsError> {
        self.check_angles(q_rad)?;
        Ok(self.tip_pose_and_jacobian(q_rad))
    }

    /// [`Self::tip_jacobian`] for angles already checked.
    fn tip_pose_and_jacobian(&self, q_rad: &[f64]) -> (Isometry3<f64>, DMatrix<f64>) {
        let frames = self.joint_frames(q_rad);
        let tip = match self.links.last() {
            Some(l) => self.link_pose_from_frames(&frames, l),
            None => Isometry3::identity(),
        };
        let p_tip = tip.translation.vector;
        let mut jac = DMatrix::zeros(6, self.dof());
        for (k, (frame, j)) in frames.iter().zip(&self.joints).enumerate() {
            let z = frame.rotation * j.axis.into_inner();
            let lin = z.cross(&(p_tip - frame.translation.vector));
            for r in 0..3 {
                jac[(r, k)] = lin[r];
                jac[(r + 3, k)] = z[r];
            }
        }
        (tip, jac)
    }

    /// Inverse kinematics of the tip: its origin at `target_m` (root frame) and its z axis along
    /// the root's +z ("spoon horizontal", tray opening upwards), rotation about z free.
    ///
    /// Damped least squares on the 6-row task (position error, `z_world - z_tip`), joint steps
    /// limited to `max_step_rad`, clamped into the joint limits after every step, with a
    /// null-space pull towards the middle of each joint range. Returns the joint angles or
    /// [`KinematicsError::IkNotConverged`] after `max_iterations`.
    pub fn ik_horizontal(
        &self,
        target_m: Vector3<f64>,
        q_seed_rad: &[f64],
        ik: &Ik,
    ) -> Result<Vec<f64>, KinematicsError> {
        self.ik_pointing(target_m, Vector3::z(), q_seed_rad, ik)
    }

    /// Inverse kinematics of the tip: its origin at `target_m` and its z axis along `normal`
    /// (any non-zero direction, normalised here), rotation about that axis free. With
    /// `normal` = +z this is [`Self::ik_horizontal`]; tilted normals tip the tray about its own
    /// centre, which is how the demonstrator pours the ball.
    pub fn ik_pointing(
        &self,
        target_m: Vector3<f64>,
        normal: Vector3<f64>,
        q_seed_rad: &[f64],
        ik: &Ik,
    ) -> Result<Vec<f64>, KinematicsError> {
        self.check_angles(q_seed_rad)?;
        if target_m.iter().any(|v| !v.is_finite()) {
            return Err(KinematicsError::NonFiniteTarget {
                target: [target_m.x, target_m.y, target_m.z],
            });
        }
        let Some(up) = normal
            .try_normalize(1e-12)
            .filter(|u| u.iter().all(|v| v.is_finite()))
        else {
            return Err(KinematicsError::BadNormal {
                normal: [normal.x, normal.y, normal.z],
            });
        };
        let n = self.dof();
        let limits = self.limits();
        let clamp = |q: &mut DVector<f64>| {
            for (qi, l) in q.iter_mut().zip(&limits) {
                *qi = qi.clamp(l.lower_rad, l.upper_rad);
            }
        };
        let mut q = DVector::from_column_slice(q_seed_rad);
        clamp(&mut q);
        let lambda2 = ik.damping * ik.damping;
        let mut last = (f64::INFINITY, f64::INFINITY);
        for _ in 0..ik.max_iterations {
            let (tip, jac) = self.tip_pose_and_jacobian(q.as_slice());
            let z_tip = tip.rotation * Vector3::z();
            let e_pos = target_m - tip.translation.vector;
            let tilt = z_tip.dot(&up).clamp(-1.0, 1.0).acos();
            last = (e_pos.norm(), tilt);
            if e_pos.norm() < ik.position_tol_m && tilt < ik.tilt_tol_rad {
                return Ok(q.as_slice().to_vec());
            }
            // d z_tip / dt = w x z_tip = -[z_tip]x w.
            let skew = -Matrix3::new(
                0.0, -z_tip.z, z_tip.y, //
                z_tip.z, 0.0, -z_tip.x, //
                -z_tip.y, z_tip.x, 0.0,
            );
            let jw = jac.rows(3, 3).into_owned();
            let jn = skew * jw;
            let mut task_jac = DMatrix::zeros(6, n);
            task_jac.rows_mut(0, 3).copy_from(&jac.rows(0, 3));
            task_jac.rows_mut(3, 3).copy_from(&jn);
            let e_up = up - z_tip;
            let err =
                DVector::from_column_slice(&[e_pos.x, e_pos.y, e_pos.z, e_up.x, e_up.y, e_up.z]);
            // J# = J^T (J J^T + lambda^2 I)^-1.
            let jjt = &task_jac * task_jac.transpose() + DMatrix::identity(6, 6) * lambda2;
            let Some(inv) = jjt.try_inverse() else {
                break;
            };
            let pinv = task_jac.transpose() * inv;
            let mut dq = &pinv * err;
            // Null-space pull to the middle of the range, scaled by the range width.
            let pull = DVector::from_iterator(
                n,
                limits.iter().zip(q.iter()).map(|(l, &qi)| {
                    let width = (l.upper_rad - l.lower_rad).max(1e-9);
                    ik.null_space_gain * (l.middle_rad() - qi) / width
                }),
            );
            // The projector uses the undamped (SVD) pseudo-inverse so that the pull does not leak
            // into the task; the task Jacobian has rank 5 (tilt is 2-D), hence the cut-off.
            let Ok(exact) = task_jac.clone().pseudo_inverse(1e-9) else {
                break;
            };
            let null = DMatrix::identity(n, n) - exact * &task_jac;
            dq += null * pull;
            let biggest = dq.amax();
            if biggest > ik.max_step_rad {
                dq *= ik.max_step_rad / biggest;
            }
            q += dq;
            clamp(&mut q);
        }
        Err(KinematicsError::IkNotConverged {
            iterations: ik.max_iterations,
            position_error_m: last.0,
            tilt_deg: last.1.to_degrees(),
        })
    }
}

/// Unchecked IK settings; [`IkParams::check`] turns them into an [`Ik`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkParams {
    /// Iteration cap (default 500).
    pub max_iterations: usize,
    /// Converged when the tip is closer than this to the target, metres (default 1e-4).
    pub position_tol_m: f64,
    /// ... and its z axis within this angle of world +z, radians (default 1e-3).
    pub tilt_tol_rad: f64,
    /// DLS damping lambda (default 0.02).
    pub damping: f64,
    /// Largest joint change per iteration, radians (default 0.2).
    pub max_step_rad: f64,
    /// Gain of the null-space pull to mid-range, per unit of normalised range (default 0.2).
    pub null_space_gain: f64,
}

impl Default for IkParams {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            position_tol_m: 1e-4,
            tilt_tol_rad: 1e-3,
            damping: 0.02,
            max_step_rad: 0.2,
            null_space_gain: 0.2,
        }
    }
}

/// Validated IK settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ik {
    max_iterations: usize,
    position_tol_m: f64,
    tilt_tol_rad: f64,
    damping: f64,
    max_step_rad: f64,
    null_space_gain: f64,
}

impl IkParams {
    pub fn check(self) -> Result<Ik, KinematicsError> {
        let positive = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(KinematicsError::IkParameter {
                    name,
                    value,
                    expected: "a finite number > 0",
                })
            }
        };
        if self.max_iterations == 0 {
            return Err(KinematicsError::IkParameter {
                name: "max_iterations",
                value: 0.0,
                expected: "at least 1",
            });
        }
        positive("position_tol_m", self.position_tol_m)?;
        positive("tilt_tol_rad", self.tilt_tol_rad)?;
        positive("damping", self.damping)?;
        positive("max_step_rad", self.max_step_rad)?;
        if !(self.null_space_gain.is_finite() && self.null_space_gain >= 0.0) {
            return Err(KinematicsError::IkParameter {
                name: "null_space_gain",
                value: self.null_space_gain,
                expected: "a finite number >= 0",
            });
        }
        Ok(Ik {
            max_iterations: self.max_iterations,
            position_tol_m: self.position_tol_m,
            tilt_tol_rad: self.tilt_tol_rad,
            damping: self.damping,
            max_step_rad: self.max_step_rad,
            null_space_gain: self.null_space_gain,
        })
    }
}

impl Default for Ik {
    fn default() -> Self {
        match IkParams::default().check() {
            Ok(ik) => ik,
            Err(e) => unreachable!("default IK parameters are valid: {e}"),
        }
    }
}

/// Angle between the z axis of `pose` and the world +z, radians.
pub fn tilt_rad(pose: &Isometry3<f64>) -> f64 {
    (pose.rotation * Vector3::z()).z.clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_LINK: &str = r#"<robot name="two">
      <link name="base"/><link name="a"/><link name="b"/><link name="tool"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="fix" type="fixed"><parent link="b"/><child link="tool"/>
        <origin xyz="1 0 0" rpy="0 0 0"/></joint>
    </robot>"#;

    #[test]
    fn planar_two_link_fk_known_answer() {
        let chain = SerialChain::from_str(TWO_LINK, "base", "tool", &["j1", "j2"]).unwrap();
        assert_eq!(chain.link_names(), ["base", "a", "b", "tool"]);
        let (a, b) = (0.3_f64, -0.7_f64);
        let p = chain.tip_pose(&[a, b]).unwrap().translation.vector;
        let want = Vector3::new(a.cos() + (a + b).cos(), a.sin() + (a + b).sin(), 1.0);
        assert!((p - want).norm() < 1e-12, "{p} vs {want}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let chain = SerialChain::from_str(TWO_LINK, "base", "tool", &["j1", "j2"]).unwrap();
        let q = [0.4, 0.9];
        let (tip, jac) = chain.tip_pose_and_jacobian(&q);
        for k in 0..2 {
            let mut qh = q;
            qh[k] += 1e-6;
            let ph = chain.tip_pose(&qh).unwrap().translation.vector;
            let fd = (ph - tip.translation.vector) / 1e-6;
            for r in 0..3 {
                assert!((fd[r] - jac[(r, k)]).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn ik_params_are_validated() {
        let bad = IkParams {
            damping: -1.0,
            ..IkParams::default()
        };
        assert!(matches!(
            bad.check(),
            Err(KinematicsError::IkParameter {
                name: "damping",
                ..
            })
        ));
    }
}
