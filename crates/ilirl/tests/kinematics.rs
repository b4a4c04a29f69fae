//! The Panda's kinematics: FK against Franka's DH table, the horizontal-spoon IK, URDF loader
//! errors naming the element and the file.

use std::f64::consts::FRAC_PI_2;

use ilirl_robot::{
    self as robot, DOF, FLANGE_LINK, Ik, IkParams, JointLimitError, KinematicsError, PANDA_JOINTS,
    SerialChain,
};
use nalgebra::{Matrix4, Vector3};
use rand::Rng;

/// Craig's modified DH: T = RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
fn mdh(a: f64, d: f64, alpha: f64, theta: f64) -> Matrix4<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix4::new(
        ct,
        -st,
        0.0,
        a, //
        st * ca,
        ct * ca,
        -sa,
        -d * sa, //
        st * sa,
        ct * sa,
        ca,
        d * ca, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// Flange pose from Franka's published table (a, d, alpha per joint; flange d = 0.107).
fn franka_dh_flange(q: &[f64]) -> Matrix4<f64> {
    const TABLE: [(f64, f64, f64); 7] = [
        (0.0, 0.333, 0.0),
        (0.0, 0.0, -FRAC_PI_2),
        (0.0, 0.316, FRAC_PI_2),
        (0.0825, 0.0, FRAC_PI_2),
        (-0.0825, 0.384, -FRAC_PI_2),
        (0.0, 0.0, FRAC_PI_2),
        (0.088, 0.0, FRAC_PI_2),
    ];
    let mut t = Matrix4::<f64>::identity();
    for (&(a, d, alpha), &qi) in TABLE.iter().zip(q) {
        t *= mdh(a, d, alpha, qi);
    }
    t * mdh(0.0, 0.107, 0.0, 0.0)
}

fn random_q(rng: &mut impl Rng, chain: &SerialChain) -> Vec<f64> {
    chain
        .limits()
        .iter()
        .map(|l| rng.gen_range(l.lower_rad..=l.upper_rad))
        .collect()
}

#[test]
fn urdf_limits_are_frankas() {
    let chain = SerialChain::from_file(
        std::path::Path::new(robot::PANDA_SPOON_URDF_PATH),
        robot::BASE_LINK,
        robot::BOWL_FRAME,
        &PANDA_JOINTS,
    )
    .unwrap();
    assert_eq!(chain.dof(), DOF);
    assert_eq!(chain.joint_names(), PANDA_JOINTS);
    let l = chain.limits();
    assert_eq!((l[3].lower_rad, l[3].upper_rad), (-3.0718, -0.0698));
    assert_eq!((l[5].lower_rad, l[5].upper_rad), (-0.0175, 3.7525));
    assert_eq!(l[0].effort_nm, 87.0);
    assert_eq!(l[6].effort_nm, 12.0);
    assert_eq!(l[6].velocity_rad_per_s, 2.61);
}

#[test]
fn flange_fk_matches_franka_dh_table() {
    let chain = robot::panda_chain().unwrap();
    let mut rng = ilirl_core::seed::stream(1, "test-fk", 0);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q = random_q(&mut rng, &chain);
        chain.check_limits(&q).unwrap();
        let ours = chain.link_pose(FLANGE_LINK, &q).unwrap().to_homogeneous();
        let dh = franka_dh_flange(&q);
        worst = worst.max((ours - dh).abs().max());
    }
    // Both are exact transforms of the same table: agreement to rounding, far below 1 mm.
    assert!(worst < 1e-9, "largest FK element difference {worst}");
}

#[test]
fn joint_limit_error_names_the_joint() {
    let chain = robot::panda_chain().unwrap();
    let mut q = robot::Q_TYPICAL;
    q[3] = 0.1;
    match chain.check_limits(&q) {
        Err(KinematicsError::JointLimit(JointLimitError {
            joint,
            position,
            min,
            max,
        })) => {
            assert_eq!(joint, "panda_joint4");
            assert_eq!((position, min, max), (0.1, -3.0718, -0.0698));
        }
        other => panic!("expected a joint limit error, got {other:?}"),
    }
    assert!(matches!(
        chain.link_pose(FLANGE_LINK, &q[..6]),
        Err(KinematicsError::WrongDof {
            expected: 7,
            got: 6
        })
    ));
}

fn malformed(from: &str, to: &str) -> String {
    let text = robot::PANDA_SPOON_URDF;
    assert!(text.contains(from), "test setup: {from:?} not in the URDF");
    text.replacen(from, to, 1)
}

#[test]
fn malformed_urdfs_get_errors_naming_the_element() {
    // Missing link: the tip frame is gone.
    let text = malformed(
        r#"<link name="spoon_bowl_center">"#,
        r#"<link name="spoon_bowl_centre">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingLink { link, .. } if link == "spoon_bowl_center"),
        "{e}"
    );
    // Missing joint: joint 3 renamed.
    let text = malformed(
        r#"<joint name="panda_joint3" type="revolute">"#,
        r#"<joint name="panda_joint3b" type="revolute">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingJoint { joint, .. } if joint == "panda_joint3"),
        "{e}"
    );
    assert!(e.to_string().contains("panda_joint3b"), "{e}");
    // Non-revolute where revolute is expected.
    let text = malformed(
        r#"<joint name="panda_joint5" type="revolute">"#,
        r#"<joint name="panda_joint5" type="prismatic">"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::NotRevolute { joint, found } if joint == "panda_joint5" && found == "prismatic"),
        "{e}"
    );
    // NaN in a joint origin.
    let text = malformed(
        r#"<origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>"#,
        r#"<origin xyz="0 NaN 0" rpy="1.5707963267948966 0 0"/>"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::NonFiniteOrigin { joint, attribute: "xyz", .. } if joint == "panda_joint3"),
        "{e}"
    );
    // A link referenced by a joint but never declared.
    let text = malformed(
        r#"<parent link="panda_link4"/>"#,
        r#"<parent link="panda_link4x"/>"#,
    );
    let e = robot::panda_chain_from_str(&text).unwrap_err();
    assert!(
        matches!(&e, KinematicsError::MissingLink { link, needed_by } if link == "panda_link4x" && needed_by.contains("panda_joint5")),
        "{e}"
    );
    // Not XML at all.
    let e = robot::panda_chain_from_str("<robot name=").unwrap_err();
    assert!(matches!(e, KinematicsError::Parse { .. }), "{e}");
}

#[test]
fn file_errors_name_the_file() {
    let dir = crate::common::tempdir().unwrap();
    let missing = dir.path().join("nope.urdf");
    let e = SerialChain::from_file(&missing, "a", "b", &[]).unwrap_err();
    assert!(matches!(e, KinematicsError::Read { .. }), "{e}");
    assert!(e.to_string().contains("nope.urdf"), "{e}");

    let bad = dir.path().join("bad.urdf");
    std::fs::write(
        &bad,
        malformed(
            r#"<joint name="panda_joint2" type="revolute">"#,
            r#"<joint name="panda_joint2" type="continuous">"#,
        ),
    )
    .unwrap();
    let e = SerialChain::from_file(&bad, robot::BASE_LINK, robot::BOWL_FRAME, &PANDA_JOINTS)
        .unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("bad.urdf") && text.contains("panda_joint2"),
        "{text}"
    );
}

/// Random horizontal-spoon configurations: IK from a random start around the typical pose
/// to the bowl position of that start.
fn horizontal_configurations(chain: &SerialChain, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let ik = Ik::default();
    let mut rng = ilirl_core::seed::stream(seed, "test-ik-targets", 0);
    let limits = chain.limits();
    let mut found = Vec::new();
    let mut attempts = 0;
    while found.len() < n {
        attempts += 1;
        assert!(attempts < 3 * n, "too few horizontal configurations found");
        let q: Vec<f64> = robot::Q_TYPICAL
            .iter()
            .zip(&limits)
            .map(|(&q0, l)| (q0 + rng.gen_range(-0.6..0.6)).clamp(l.lower_rad, l.upper_rad))
            .collect();
        let target = chain.tip_pose(&q).unwrap().translation.vector;
        if let Ok(qh) = chain.ik_horizontal(target, &q, &ik) {
            found.push(qh);
        }
    }
    found
}

#[test]
fn ik_reaches_random_horizontal_targets_within_limits() {
    let chain = robot::panda_chain().unwrap();
    let ik = Ik::default();
    let targets = horizontal_configurations(&chain, 40, 3);
    for qh in &targets {
        let target = chain.tip_pose(qh).unwrap().translation.vector;
        // Solve from the typical pose, not from the configuration that generated the target.
        let q = chain
            .ik_horizontal(target, &robot::Q_TYPICAL, &ik)
            .unwrap_or_else(|e| panic!("target {target:?}: {e}"));
        chain.check_limits(&q).unwrap();
        let pose = chain.tip_pose(&q).unwrap();
        let err_m = (pose.translation.vector - target).norm();
        let tilt_deg = robot::tilt_rad(&pose).to_degrees();
        assert!(err_m < 1e-3, "position error {err_m} m");
        assert!(tilt_deg < 1.0, "tilt {tilt_deg} deg");
    }
}

#[test]
fn ik_reports_unreachable_targets() {
    let chain = robot::panda_chain().unwrap();
    let ik = IkParams {
        max_iterations: 200,
        ..IkParams::default()
    }
    .check()
    .unwrap();
    let far = Vector3::new(2.0, 0.0, 0.5);
    let e = chain
        .ik_horizontal(far, &robot::Q_TYPICAL, &ik)
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::IkNotConverged { iterations: 200, position_error_m, .. } if position_error_m > 0.5),
        "{e}"
    );
}
