//! Crashes found by `ilirl fuzz`, one named test each (the input rebuilt by hand from a valid
//! file, so the test does not depend on the fuzzer's random streams), and the fuzz command
//! itself: a short run of every reader is clean and its interface checks its arguments.
//!
//! Each test reproduces a crash `ilirl fuzz` found (now fixed) or checks the command itself.

use std::io::Cursor;

use ilirl_io::mcap_ros2;
use ilirl_sim::{Scene, SceneParams};

use crate::common::{ilirl, tempdir};

// ------------------------------------------------------------------------------------------
// URDF: values the loader accepts that make rapier or parry panic at the first step
// ------------------------------------------------------------------------------------------

/// The embedded URDF with `from` (which must occur once) replaced by `to`.
fn urdf_with(from: &str, to: &str) -> String {
    let text = ilirl_robot::PANDA_SPOON_URDF;
    assert_eq!(
        text.matches(from).count(),
        1,
        "test setup: {from:?} is not unique"
    );
    text.replacen(from, to, 1)
}

/// What the fuzzer does with a URDF: build the scene with the default parameters; if that is
/// accepted, set the middle of the joint limits and step three times. Either the URDF is
/// refused or the arm stays finite; a panic fails the test.
fn refused_or_simulated(urdf: &str) {
    let Ok(mut scene) = Scene::from_urdf_str(urdf, &SceneParams::default()) else {
        return;
    };
    let mut q = [0.0; ilirl_robot::DOF];
    for (q, l) in q.iter_mut().zip(scene.chain().limits()) {
        *q = l.middle_rad();
    }
    if scene.set_initial_configuration(&q).is_err() {
        return;
    }
    for _ in 0..3 {
        scene.step();
    }
    assert!(scene.joint_positions().iter().all(|q| q.is_finite()));
}

/// `ilirl fuzz --reader urdf --seed 0 --iteration 1054` (and 4250, 4946, 5746, 5934, 9201,
/// 9551, 12198): a link's centre of mass (`<inertial><origin xyz>`) at 1e15 m or more, finite
/// in f64, passes `kinematics::validate`; rapier's f32 world turns it into inf/NaN and the first
/// step panics in `unit_joint_motor_constraint` (`f32::clamp`: "min > max, or either was NaN").
#[test]
fn urdf_centre_of_mass_far_away_does_not_panic_the_simulator() {
    for value in ["1e15", "9223372036854775807", "1e29", "1e308"] {
        let urdf = urdf_with(
            r#"<origin xyz="-0.05113 0.05825 0.01698" rpy="0 0 0"/>"#,
            &format!(r#"<origin xyz="{value} 0.05825 0.01698" rpy="0 0 0"/>"#),
        );
        refused_or_simulated(&urdf);
    }
}

/// Found in review: a joint's `<origin xyz>` far away (1e5 or 1e8 m, under the readers' 1e9
/// bound on numbers) passed validation, which bounded every other origin to 100 m but not the
/// joints'. Now refused, naming the joint; the simulator is never reached.
#[test]
fn urdf_joint_origin_far_away_is_refused() {
    for value in ["1e5", "1e8"] {
        let urdf = urdf_with(
            r#"<origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>"#,
            &format!(r#"<origin xyz="{value} 0 0" rpy="1.5707963267948966 0 0"/>"#),
        );
        let err = ilirl_robot::panda_chain_from_str(&urdf)
            .err()
            .unwrap_or_else(|| panic!("a joint origin at {value} m was accepted"));
        let text = format!("{err:#}");
        assert!(
            text.contains("panda_joint4") && text.contains("100 m"),
            "{text}"
        );
        refused_or_simulated(&urdf);
    }
}

/// `ilirl fuzz --reader urdf --seed 0 --iteration 5068` (and 6012): a collision box or cylinder
/// 1.8e19 m long passes validation (only > 0 is checked); the first step panics in parry's EPA
/// (`epa3.rs:100`, "index out of bounds: the len is 2 but the index is 2").
#[test]
fn urdf_huge_collision_shape_does_not_panic_the_simulator() {
    let box_wall = r#"<collision name="tray_wall_left">
      <origin xyz="0.185 0.032 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.07 0.006 0.015"/></geometry>"#;
    let cylinder = r#"<collision name="link7_bump_cyl">
      <origin xyz="0.042426406871 0.042426406871 0.077" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>"#;
    for (from, to) in [
        (
            box_wall,
            box_wall.replace("0.07 0.006", "18446744073709551615 0.006"),
        ),
        (
            cylinder,
            cylinder.replace(r#"length="0.01""#, r#"length="18446744073709551615""#),
        ),
    ] {
        refused_or_simulated(&urdf_with(from, &to));
    }
}

// ------------------------------------------------------------------------------------------
// MCAP: a stored chunk whose last record runs past the chunk
// ------------------------------------------------------------------------------------------

/// One JointState message on `/joint_states` in a chunk without compression (as rosbag2
/// writes by default), written with the `mcap` crate.
fn stored_chunk_recording() -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let schema = w
        .add_schema(
            mcap_ros2::JOINT_STATE_SCHEMA,
            "ros2msg",
            mcap_ros2::joint_state_schema().as_bytes(),
        )
        .unwrap();
    let channel = w
        .add_channel(schema, "/joint_states", "cdr", &Default::default())
        .unwrap();
    // Header {stamp 1 s, frame ""}, one joint, one position, no velocity, no effort.
    let mut cdr = vec![0, 1, 0, 0];
    cdr.extend_from_slice(&1u32.to_le_bytes());
    cdr.extend_from_slice(&0u32.to_le_bytes());
    cdr.extend_from_slice(&1u32.to_le_bytes());
    cdr.extend_from_slice(&[0, 0, 0, 0]);
    cdr.extend_from_slice(&1u32.to_le_bytes());
    cdr.extend_from_slice(&13u32.to_le_bytes());
    cdr.extend_from_slice(b"panda_joint1\0\0\0\0");
    cdr.extend_from_slice(&1u32.to_le_bytes());
    cdr.extend_from_slice(&[0; 4]);
    cdr.extend_from_slice(&0.5f64.to_le_bytes());
    cdr.extend_from_slice(&0u32.to_le_bytes());
    cdr.extend_from_slice(&0u32.to_le_bytes());
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 0,
        log_time: 1_000_000_000,
        publish_time: 1_000_000_000,
    };
    w.write_to_known_channel(&header, &cdr).unwrap();
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// `ilirl fuzz --reader mcap --seed 0 --iteration 3277` (and 1116, 12032, 13508, 16215,
/// 18041): in a chunk stored without compression, a record whose length runs past the chunk's
/// end (but not past the file's) makes mcap 0.25's linear reader subtract past zero
/// (`sans_io/linear_reader.rs:695`, `compressed_remaining -= ...`: "attempt to subtract with
/// overflow" with overflow checks, as in the dev profile; in release it wraps and reads the
/// rest of the file as chunk records). `chunks::check_chunks` skips stored chunks.
#[test]
fn mcap_stored_chunk_record_longer_than_its_chunk_is_an_error() {
    let mut bytes = stored_chunk_recording();
    let intact = mcap_ros2::decode(&bytes, &["panda_joint1"]).unwrap();
    assert_eq!(intact.samples[0].position, [0.5]);
    // The first top-level chunk (opcode 0x06) after the magic.
    let mut at = 8;
    loop {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            break;
        }
        at += 9 + len;
    }
    let body = at + 9;
    let compression_len = u32::from_le_bytes(bytes[body + 28..body + 32].try_into().unwrap());
    assert_eq!(compression_len, 0, "test setup: the chunk is stored");
    // No CRC (0 = not computed), so the reader walks the records one by one.
    bytes[body + 24..body + 28].copy_from_slice(&[0; 4]);
    let records = body + 32 + 8;
    let records_len = u64::from_le_bytes(bytes[body + 32..body + 40].try_into().unwrap()) as usize;
    // Walk to the chunk's last record and make it one byte longer than what is left.
    let mut r = records;
    loop {
        let len = u64::from_le_bytes(bytes[r + 1..r + 9].try_into().unwrap()) as usize;
        if r + 9 + len >= records + records_len {
            bytes[r + 1..r + 9].copy_from_slice(&(len as u64 + 1).to_le_bytes());
            break;
        }
        r += 9 + len;
    }
    let result = mcap_ros2::decode(&bytes, &["panda_joint1"]);
    assert!(result.is_err(), "a corrupt chunk was accepted");
}

// ------------------------------------------------------------------------------------------
// The fuzz command
// ------------------------------------------------------------------------------------------

fn text(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

#[test]
fn fuzz_runs_every_reader_and_reports_executions_and_errors() {
    let o = ilirl(&["fuzz", "--reader", "all", "--runs", "40", "--seed", "0"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(0), "{t}");
    for reader in ["mdp-json", "rrd", "mcap", "urdf"] {
        let row = t
            .lines()
            .find(|l| l.starts_with(&format!("| {reader} |")))
            .unwrap_or_else(|| panic!("no row for {reader}: {t}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], "40", "executions of {reader}: {row}");
        assert_eq!(cells[7], "0", "crashes of {reader}: {row}");
    }
}

#[test]
fn fuzz_checks_its_arguments() {
    for args in [
        &["fuzz", "--runs", "0"][..],
        &["fuzz", "--runs", "10000001"],
        &["fuzz", "--reader", "png"],
        &["fuzz", "--max-secs-per-input", "0"],
        &["fuzz", "--max-secs-per-input", "nan"],
    ] {
        let o = ilirl(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
    }
}

#[test]
fn fuzz_replays_a_file_and_writes_nothing_for_a_clean_one() {
    let dir = tempdir().unwrap();
    let file = dir.path().join("input.json");
    std::fs::write(&file, br#"{"n_states": 1e400}"#).unwrap();
    let crashes = dir.path().join("crashes");
    let o = ilirl(&[
        "fuzz",
        "--reader",
        "mdp-json",
        "--replay",
        file.to_str().unwrap(),
        "--crashes",
        crashes.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(std::fs::read_dir(&crashes).unwrap().count(), 0);
}
