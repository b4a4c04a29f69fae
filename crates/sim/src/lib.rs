//! The physics scene: the Panda with its spoon loaded from the URDF into rapier3d, a table, a
//! cup, an obstacle and a ball, stepped at a fixed time step. This is the only module that
//! uses rapier; every rapier pose or position it hands out (f32, glam) becomes ours (f64,
//! nalgebra) in one function, [`pose_from_rapier`]; joint angles are read as `f64` casts of
//! rapier's generalized coordinates in [`Scene::joint_positions`].
//!
//! The settings and their checks are in `params` ([`SceneParams`], with the cup and obstacle
//! as plain geometry for the planner and the recordings: [`SceneParams::workspace`]); the
//! scene is built as its parts, arm first, then table, cup, obstacle and ball.
//!
//! Layer "edges": may use `robot` and core; must not import `experiment` or `cli`.
//!
//! # Choices (and why)
//! * **Motorised multibody, not kinematic bodies.** The arm is inserted with
//!   `insert_using_multibody_joints` (reduced coordinates, `DISABLE_SELF_CONTACTS`, root fixed)
//!   and each of the 7 revolute joints gets a position motor on `JointAxis::AngX` (the axis
//!   rapier3d-urdf maps every URDF joint axis onto; the angle is `coords()[3]`). The motors use
//!   `MotorModel::ForceBased`, so stiffness is in N m/rad, damping in N m s/rad and the max
//!   force is the URDF effort limit in N m: the arm cannot do what the real Panda could not.
//!   A kinematic arm would follow any target exactly, teleporting through contacts and
//!   ignoring torque limits; the multibody is also what rapier's reduced-coordinate solver
//!   handles best (no joint drift).
//! * **Gravity sag.** rapier's position motors have no gravity compensation. We raise the
//!   stiffness instead of adding feed-forward: 6000 N m/rad (damping 300 N m s/rad) on joints
//!   1-4 and 1000 N m/rad (30) on 5-7; the springs are implicit, so this is stable at our dt.
//!   Measured: after a 1 s move and 1 s of settling the largest error is 0.0035 rad (joint 2,
//!   about 21 N m of gravity torque), joint 4 0.0032 rad, the wrist joints under 0.0013 rad;
//!   the test demands 0.01 rad.
//! * **Time step** 1/240 s (`SceneParams::dt_secs`) with 8 solver iterations
//!   (`solver_iterations`); `length_unit` stays 1 (metres). With these the ball held in the
//!   horizontal tray for 2 s stays within 0.4 mm of its resting point (4 iterations: 0.45 mm),
//!   sinking 0.35 mm into the floor (rapier's allowed penetration).
//! * **What tilting does** (tray geometry in the URDF: the ball's centre is 5 mm above the
//!   15 mm walls, so statically it only rolls over a wall beyond 75.5 deg): raising joint 6
//!   by 60 deg over 0.5 s throws the ball out (the tray also swings upwards); lowering it keeps
//!   the ball, pressed against the far wall, up to 70 deg and drops it by 80 deg; 30 deg either
//!   way keeps it.
//! * The ball has CCD enabled, friction 0.6, restitution 0.05, mass 0.05 kg; no body sleeps.
//! * Gravity (0, 0, -9.81): the URDF and the world are z-up. The table top is the plane z = 0,
//!   on which the robot base stands at the origin.

pub mod demo;
mod params;
pub mod rollout;

pub use params::SceneParams;

use std::time::Instant;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot, UrdfRobotHandles};

use ilirl_robot::{self as robot, DOF, KinematicsError, SerialChain};

/// Errors of scene construction and use.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("simulation parameter {name} = {value} is out of range: expected {expected}")]
    Parameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("scene position {name} = {value:?} m is out of range: expected {expected}")]
    Position {
        name: &'static str,
        value: [f64; 3],
        expected: &'static str,
    },
    #[error("cannot read URDF file {path}: {source}")]
    Read {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("URDF file {path}: {source}")]
    InFile {
        path: std::path::PathBuf,
        #[source]
        source: Box<SimError>,
    },
    #[error("the rapier robot has no {what} named {name} (the URDF and the loader disagree)")]
    MissingInRapier { what: &'static str, name: String },
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error(transparent)]
    Plan(#[from] ilirl_robot::control::PlanError),
    #[error("a rollout needs at least one target component (the MDP has no states)")]
    NoComponents,
    #[error(
        "{what} {index} is not a state: there are {count} components (states 0..={last}); \
         the goal, the policy and `assign` must return indices into `components`",
        last = count.saturating_sub(1)
    )]
    StateOutOfRange {
        what: &'static str,
        index: usize,
        count: usize,
    },
    #[error("target component {index}: its {field} is not finite")]
    ComponentNotFinite { index: usize, field: &'static str },
    #[error(transparent)]
    Control(#[from] ilirl_robot::control::ControlError),
}

/// rapier (f32, glam) pose to ours (f64, nalgebra): the one place this conversion happens.
pub fn pose_from_rapier(pose: &Pose) -> Isometry3<f64> {
    let t = pose.translation;
    let q = pose.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::new_normalize(Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// Our position to rapier's (inputs: placements, the ball); the reverse of [`pose_from_rapier`].
fn vector_to_rapier(v: Vector3<f64>) -> Vector {
    Vector::new(v.x as Real, v.y as Real, v.z as Real)
}

/// The running physics scene.
pub struct Scene {
    world: PhysicsWorld,
    chain: SerialChain,
    /// Multibody joint handles of panda_joint1..7.
    joints: [MultibodyJointHandle; DOF],
    bowl_body: RigidBodyHandle,
    ball: RigidBodyHandle,
    ball_radius_m: f64,
    cup_floor_center_m: Vector3<f64>,
    cup_inner_radius_m: f64,
    cup_height_m: f64,
    targets_rad: [f64; DOF],
    steps: u64,
}

const TABLE_HALF_EXTENTS_M: [f64; 3] = [1.2, 1.2, 0.02];

/// A world without bodies: gravity along -z, the fixed time step and solver iterations.
fn empty_world(params: &SceneParams) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = params.dt_secs as Real;
    world.integration_parameters.num_solver_iterations = params.solver_iterations;
    world
}

/// Inserts the arm of `robot_desc` (checked as `chain`) as a multibody with its root fixed,
/// self-contacts off and its 7 joints motorised; returns the joints' handles and the tray's
/// body.
fn insert_arm(
    world: &mut PhysicsWorld,
    robot_desc: &urdf_rs::Robot,
    chain: &SerialChain,
    params: &SceneParams,
) -> Result<([MultibodyJointHandle; DOF], RigidBodyHandle), SimError> {
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        // Keep every link (spoon_bowl_center has an inertial anyway): names stay 1:1.
        squeeze_empty_fixed_links: false,
        rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
        ..Default::default()
    };
    let urdf_robot = UrdfRobot::from_robot(robot_desc, options, std::path::Path::new("."));
    let link_names: Vec<String> = urdf_robot
        .links
        .iter()
        .map(|l| {
            robot_desc
                .links
                .get(l.urdf_link_index)
                .map(|x| x.name.clone())
                .unwrap_or_default()
        })
        .collect();
    let joint_names: Vec<String> = urdf_robot
        .joints
        .iter()
        .map(|j| {
            robot_desc
                .joints
                .get(j.source_urdf_joint_index())
                .map(|x| x.name.clone())
                .unwrap_or_default()
        })
        .collect();
    let handles = urdf_robot.insert_using_multibody_joints(
        &mut world.bodies,
        &mut world.colliders,
        &mut world.multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let joints = motorise_joints(world, &handles, &joint_names, chain, params)?;
    let bowl_body = link_names
        .iter()
        .position(|n| n == robot::BOWL_FRAME)
        .and_then(|i| handles.links.get(i))
        .map(|l| l.body)
        .ok_or_else(|| SimError::MissingInRapier {
            what: "link",
            name: robot::BOWL_FRAME.to_string(),
        })?;
    Ok((joints, bowl_body))
}

/// The multibody joints of panda_joint1..7 (`joint_names` are the URDF names of `handles`'
/// joints), each given a force-based position motor on its angle (target 0 until
/// [`Scene::set_joint_targets`]; the URDF effort limit as its largest torque).
fn motorise_joints(
    world: &mut PhysicsWorld,
    handles: &UrdfRobotHandles<Option<MultibodyJointHandle>>,
    joint_names: &[String],
    chain: &SerialChain,
    params: &SceneParams,
) -> Result<[MultibodyJointHandle; DOF], SimError> {
    let limits = chain.limits();
    let mut joints = Vec::with_capacity(DOF);
    for (k, name) in robot::PANDA_JOINTS.iter().enumerate() {
        let missing = || SimError::MissingInRapier {
            what: "multibody joint",
            name: name.to_string(),
        };
        let handle = joint_names
            .iter()
            .position(|n| n == name)
            .and_then(|i| handles.joints.get(i))
            .and_then(|h| h.joint)
            .ok_or_else(missing)?;
        let (mb, link_id) = world.multibody_joints.get_mut(handle).ok_or_else(missing)?;
        let effort = limits.get(k).map_or(0.0, |l| l.effort_nm);
        if let Some(link) = mb.link_mut(link_id) {
            link.joint
                .data
                .set_motor_model(JointAxis::AngX, MotorModel::ForceBased)
                .set_motor_position(
                    JointAxis::AngX,
                    0.0,
                    params.stiffness_nm_per_rad[k] as Real,
                    params.damping_nms_per_rad[k] as Real,
                )
                .set_motor_max_force(JointAxis::AngX, effort as Real);
        }
        joints.push(handle);
    }
    joints.try_into().map_err(|_| SimError::MissingInRapier {
        what: "set of 7 joints",
        name: "panda_joint1..7".to_string(),
    })
}

/// The table: a fixed box whose top surface is the plane z = 0.
fn insert_table(world: &mut PhysicsWorld) {
    let [tx, ty, tz] = TABLE_HALF_EXTENTS_M;
    world.insert(
        RigidBodyBuilder::fixed().translation(Vector::new(0.3, 0.0, -tz as Real)),
        ColliderBuilder::cuboid(tx as Real, ty as Real, tz as Real).friction(0.7),
    );
}

/// The cup: a floor plate plus 16 wall staves around a circle, all fixed.
fn insert_cup(world: &mut PhysicsWorld, params: &SceneParams) {
    let c = Vector3::from(params.cup_floor_center_m);
    let wall = 0.005;
    let floor_half = 0.005;
    world.insert(
        RigidBodyBuilder::fixed()
            .translation(vector_to_rapier(c - Vector3::new(0.0, 0.0, floor_half))),
        ColliderBuilder::cylinder(
            floor_half as Real,
            (params.cup_inner_radius_m + wall) as Real,
        )
        .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0))
        .friction(0.7),
    );
    let n_staves = 16;
    let r_mid = params.cup_inner_radius_m + 0.5 * wall;
    let stave_half_width = r_mid * (std::f64::consts::PI / n_staves as f64).tan() + 0.5 * wall;
    for i in 0..n_staves {
        let a = 2.0 * std::f64::consts::PI * i as f64 / n_staves as f64;
        let centre = c + Vector3::new(r_mid * a.cos(), r_mid * a.sin(), 0.5 * params.cup_height_m);
        world.insert(
            RigidBodyBuilder::fixed()
                .translation(vector_to_rapier(centre))
                .rotation(Vector::new(0.0, 0.0, a as Real)),
            ColliderBuilder::cuboid(
                (0.5 * wall) as Real,
                stave_half_width as Real,
                (0.5 * params.cup_height_m) as Real,
            ),
        );
    }
}

/// The obstacle: a fixed box.
fn insert_obstacle(world: &mut PhysicsWorld, params: &SceneParams) {
    let [hx, hy, hz] = params.obstacle_half_extents_m;
    world.insert(
        RigidBodyBuilder::fixed()
            .translation(vector_to_rapier(Vector3::from(params.obstacle_center_m))),
        ColliderBuilder::cuboid(hx as Real, hy as Real, hz as Real),
    );
}

/// The ball (CCD on, never sleeping), parked on the table until
/// [`Scene::set_initial_configuration`] puts it in the tray.
fn insert_ball(world: &mut PhysicsWorld, params: &SceneParams) -> RigidBodyHandle {
    let (ball, _) = world.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.3, 0.6, params.ball_radius_m as Real))
            .ccd_enabled(true)
            .can_sleep(false),
        ColliderBuilder::ball(params.ball_radius_m as Real)
            .mass(params.ball_mass_kg as Real)
            .friction(params.ball_friction as Real)
            .restitution(params.ball_restitution as Real),
    );
    ball
}

impl Scene {
    /// The scene with the embedded `urdf/panda_spoon.urdf`, arm at all-zero joint angles
    /// (call [`Self::set_initial_configuration`] before stepping).
    pub fn new(params: &SceneParams) -> Result<Self, SimError> {
        Self::from_urdf_str(robot::PANDA_SPOON_URDF, params)
    }

    /// The scene with the robot from a URDF file; errors name the file.
    pub fn from_urdf_file(path: &std::path::Path, params: &SceneParams) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_urdf_str(&text, params).map_err(|e| SimError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// The scene with the robot from URDF text (must contain the Panda chain and spoon frame):
    /// the arm first, then the table, the cup, the obstacle and the ball (rapier's handles, and
    /// so the bits of every step, follow this order).
    pub fn from_urdf_str(urdf: &str, params: &SceneParams) -> Result<Self, SimError> {
        params.check()?;
        // Parse and validate with our own loader first: rapier3d-urdf indexes links by name and
        // would panic on a joint naming a missing link, and rapier and parry panic on NaN or
        // negative masses, inertias and sizes. `from_robot` validates the whole robot
        // (`robot::kinematics::validate`); collision meshes, which rapier3d-urdf here would
        // drop silently, are refused.
        let robot_desc = urdf_rs::read_from_string(urdf).map_err(|e| {
            SimError::Kinematics(KinematicsError::Parse {
                message: e.to_string(),
            })
        })?;
        let chain = SerialChain::from_robot(
            &robot_desc,
            robot::BASE_LINK,
            robot::BOWL_FRAME,
            &robot::PANDA_JOINTS,
        )?;
        robot::kinematics::check_collision_primitives(&robot_desc)?;
        let mut world = empty_world(params);
        let (joints, bowl_body) = insert_arm(&mut world, &robot_desc, &chain, params)?;
        insert_table(&mut world);
        insert_cup(&mut world, params);
        insert_obstacle(&mut world, params);
        let ball = insert_ball(&mut world, params);
        Ok(Self {
            world,
            chain,
            joints,
            bowl_body,
            ball,
            ball_radius_m: params.ball_radius_m,
            cup_floor_center_m: Vector3::from(params.cup_floor_center_m),
            cup_inner_radius_m: params.cup_inner_radius_m,
            cup_height_m: params.cup_height_m,
            targets_rad: [0.0; DOF],
            steps: 0,
        })
    }

    /// The kinematic chain of the loaded robot (limits, FK, IK).
    pub fn chain(&self) -> &SerialChain {
        &self.chain
    }

    /// Fixed time step, seconds.
    pub fn dt_secs(&self) -> f64 {
        self.world.integration_parameters.dt as f64
    }

    /// Simulated time since construction, seconds.
    pub fn time_secs(&self) -> f64 {
        self.steps as f64 * self.dt_secs()
    }

    /// Teleports the arm to `q_rad` at rest, sets the motor targets there and puts the ball at
    /// rest in the tray: at the spoon_bowl_center frame plus one radius along its z axis.
    pub fn set_initial_configuration(&mut self, q_rad: &[f64; DOF]) -> Result<(), SimError> {
        self.chain.check_limits(q_rad)?;
        let current = self.joint_positions();
        // (joint index, generalized-coordinate index) of each arm joint.
        let ids: Vec<(usize, usize)> = self
            .joints
            .iter()
            .enumerate()
            .filter_map(|(k, &h)| {
                self.world
                    .multibody_joints
                    .get(h)
                    .and_then(|(m, link_id)| m.link(link_id))
                    .map(|link| (k, link.assembly_id()))
            })
            .collect();
        // All seven joints belong to one multibody (the arm).
        let Some((mb, _)) = self.world.multibody_joints.get_mut(self.joints[0]) else {
            return Err(SimError::MissingInRapier {
                what: "multibody joint",
                name: robot::PANDA_JOINTS[0].to_string(),
            });
        };
        let mut disp: Vec<Real> = vec![0.0; mb.ndofs()];
        for (k, assembly_id) in ids {
            if let Some(d) = disp.get_mut(assembly_id) {
                *d = (q_rad[k] - current[k]) as Real;
            }
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        for rb in self.arm_bodies() {
            if let Some(body) = self.world.bodies.get_mut(rb) {
                body.set_linvel(Vector::ZERO, true);
                body.set_angvel(Vector::ZERO, true);
            }
        }
        self.set_joint_targets(q_rad)?;
        let bowl = self.spoon_frame();
        let ball_at = bowl * nalgebra::Point3::new(0.0, 0.0, self.ball_radius_m);
        self.set_ball_position(ball_at.coords)
    }

    fn arm_bodies(&self) -> Vec<RigidBodyHandle> {
        match self.world.multibody_joints.get(self.joints[0]) {
            Some((mb, _)) => mb.links().map(|l| l.rigid_body_handle()).collect(),
            None => Vec::new(),
        }
    }

    /// Sets the motor targets of the 7 joints (must be within the joint limits).
    pub fn set_joint_targets(&mut self, q_rad: &[f64; DOF]) -> Result<(), SimError> {
        self.chain.check_limits(q_rad)?;
        for (k, &h) in self.joints.iter().enumerate() {
            if let Some((mb, link_id)) = self.world.multibody_joints.get_mut(h)
                && let Some(link) = mb.link_mut(link_id)
            {
                let m = link.joint.data.motor(JointAxis::AngX).copied();
                let (stiffness, damping) = m.map_or((0.0, 0.0), |m| (m.stiffness, m.damping));
                link.joint.data.set_motor_position(
                    JointAxis::AngX,
                    q_rad[k] as Real,
                    stiffness,
                    damping,
                );
            }
        }
        self.targets_rad = *q_rad;
        Ok(())
    }

    /// The current motor targets, radians.
    pub fn joint_targets(&self) -> [f64; DOF] {
        self.targets_rad
    }

    /// Advances the world by one fixed time step.
    pub fn step(&mut self) {
        self.world.step();
        self.steps += 1;
    }

    /// The 7 joint angles, radians.
    pub fn joint_positions(&self) -> [f64; DOF] {
        let mut q = [0.0; DOF];
        for (qk, &h) in q.iter_mut().zip(&self.joints) {
            if let Some((mb, link_id)) = self.world.multibody_joints.get(h)
                && let Some(link) = mb.link(link_id)
            {
                *qk = link.joint.coords()[3] as f64;
            }
        }
        q
    }

    /// World position of the ball centre, metres.
    pub fn ball_position(&self) -> Vector3<f64> {
        match self.world.bodies.get(self.ball) {
            Some(b) => pose_from_rapier(b.position()).translation.vector,
            None => Vector3::repeat(f64::NAN),
        }
    }

    /// World pose of the ball (its orientation shows the rolling), metres.
    pub fn ball_pose(&self) -> Isometry3<f64> {
        match self.world.bodies.get(self.ball) {
            Some(b) => pose_from_rapier(b.position()),
            None => Isometry3::translation(f64::NAN, f64::NAN, f64::NAN),
        }
    }

    /// Cup inner radius and wall height, metres.
    pub fn cup_size(&self) -> (f64, f64) {
        (self.cup_inner_radius_m, self.cup_height_m)
    }

    /// Teleports the ball, at rest, to `p_m` (world, metres); e.g. above the cup in tests.
    pub fn set_ball_position(&mut self, p_m: Vector3<f64>) -> Result<(), SimError> {
        if p_m.iter().any(|v| !v.is_finite()) {
            return Err(SimError::Position {
                name: "ball position",
                value: [p_m.x, p_m.y, p_m.z],
                expected: "finite",
            });
        }
        if let Some(ball) = self.world.bodies.get_mut(self.ball) {
            ball.set_position(Pose::from_translation(vector_to_rapier(p_m)), true);
            ball.set_linvel(Vector::ZERO, true);
            ball.set_angvel(Vector::ZERO, true);
        }
        Ok(())
    }

    /// Centre of the cup's inside bottom (world, metres).
    pub fn cup_floor_center(&self) -> Vector3<f64> {
        self.cup_floor_center_m
    }

    /// `world_from_bowl`: the world pose of the spoon_bowl_center frame.
    pub fn spoon_frame(&self) -> Isometry3<f64> {
        match self.world.bodies.get(self.bowl_body) {
            Some(b) => pose_from_rapier(b.position()),
            None => Isometry3::identity(),
        }
    }

    /// The ball centre in the bowl frame, metres.
    pub fn ball_in_bowl_frame(&self) -> Vector3<f64> {
        self.spoon_frame()
            .inverse_transform_point(&self.ball_position().into())
            .coords
    }

    /// The ball is within the tray: inside its walls (x, y within the 29 mm inner half width)
    /// and no higher than two radii above the tray floor.
    pub fn ball_in_spoon(&self) -> bool {
        let p = self.ball_in_bowl_frame();
        p.x.abs() <= 0.029 && p.y.abs() <= 0.029 && p.z > 0.0 && p.z <= 2.0 * self.ball_radius_m
    }

    /// The ball centre is inside the cup: within its inner radius and below its rim.
    pub fn ball_in_cup(&self) -> bool {
        let d = self.ball_position() - self.cup_floor_center_m;
        (d.x * d.x + d.y * d.y).sqrt() < self.cup_inner_radius_m
            && d.z > 0.0
            && d.z < self.cup_height_m
    }
}

/// Simulated seconds per wall-clock second for `seconds_simulated` of the default scene with
/// the arm moving joints 1 and 7 slowly and the ball in the tray (one thread).
pub fn measure_speed(seconds_simulated: f64) -> Result<f64, SimError> {
    let mut scene = Scene::new(&SceneParams::default())?;
    scene.set_initial_configuration(&robot::Q_TYPICAL)?;
    let steps = (seconds_simulated / scene.dt_secs()).ceil().max(1.0) as u64;
    let start = Instant::now();
    for i in 0..steps {
        let t = i as f64 * scene.dt_secs();
        let mut q = robot::Q_TYPICAL;
        q[0] += 0.3 * (0.5 * t).sin();
        q[6] += 0.2 * (0.7 * t).sin();
        scene.set_joint_targets(&q)?;
        scene.step();
    }
    let wall = start.elapsed().as_secs_f64().max(1e-9);
    Ok(steps as f64 * scene.dt_secs() / wall)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_conversion_keeps_translation_and_rotation() {
        let p = Pose::from_parts(
            Vector::new(1.0, -2.0, 0.5),
            Rotation::from_axis_angle(Vector::new(0.0, 0.0, 1.0), 0.5),
        );
        let ours = pose_from_rapier(&p);
        assert!((ours.translation.vector - Vector3::new(1.0, -2.0, 0.5)).norm() < 1e-6);
        assert!((ours.rotation.angle() - 0.5).abs() < 1e-6);
        assert!((ours.rotation.axis().unwrap().z - 1.0).abs() < 1e-6);
    }
}
