use std::path::Path;
use std::process::Output;

use crate::common::ilirl;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn export_then_solve_gives_a_policy_and_feature_expectation() {
    let dir = crate::common::tempdir().unwrap();
    let file = dir.path().join("hanoi.json");
    let f = file.to_str().unwrap();
    let out = ilirl(&["mdp", "export", "hanoi", "--out", f]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = ilirl(&["mdp", "solve", f]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let policy = v["policy"].as_array().unwrap();
    assert_eq!(policy.len(), 81);
    for row in policy {
        let total: f64 = row
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
    assert_eq!(v["feature_expectation"].as_array().unwrap().len(), 81);
    assert_eq!(v["value"].as_array().unwrap().len(), 81);
    // The exported file carries its demonstrations and true weights.
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(doc["demonstrations"].as_array().unwrap().len(), 81);
    assert_eq!(doc["true_weights"].as_array().unwrap().len(), 81);
}

#[test]
fn bad_files_and_parameters_exit_2_with_a_message() {
    let dir = crate::common::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"n_states\": 2,").unwrap();
    let b = bad.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["mdp", "solve", b, "--weights", "1"], "bad.json"),
        (
            vec!["mdp", "solve", "/nonexistent/x.json", "--weights", "1"],
            "cannot read",
        ),
        (
            vec![
                "experiment",
                "--strategies",
                "random,greedy",
                "--seeds",
                "2",
            ],
            "unknown strategy \"greedy\"",
        ),
        (
            vec!["experiment", "--strategies", "spirl--0.1", "--seeds", "2"],
            "lambda step",
        ),
        (
            vec!["experiment", "--slip", "1.5", "--seeds", "2"],
            "--slip must be a probability",
        ),
        (vec!["experiment", "--seeds", "4000000000"], "GiB"),
        (vec!["experiment", "--env", "grid9"], "unknown environment"),
        (vec!["experiment", "--mc-rollouts", "0"], "--mc-rollouts"),
    ];
    for (args, needle) in cases {
        let out = ilirl(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(needle),
            "{args:?}: expected {needle:?} in {}",
            stderr(&out)
        );
        assert!(!stderr(&out).contains("panicked"), "{args:?}");
    }
}

#[test]
fn a_bad_vector_width_request_exits_2_before_any_work() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(["experiment", "--env", "hanoi", "--seeds", "1"])
        .env("ILIRL_SIMD", "sse9")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("ILIRL_SIMD") && err.contains("portable, avx2 or avx512"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
    // The portable build runs anywhere.
    let ok = std::process::Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(["experiment", "--env", "hanoi", "--seeds", "1"])
        .env("ILIRL_SIMD", "portable")
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", stderr(&ok));
}

#[test]
fn experiment_writes_its_summary_atomically() {
    let dir = crate::common::tempdir().unwrap();
    let path = dir.path().join("out").join("s.json");
    let p = path.to_str().unwrap();
    let out = ilirl(&[
        "experiment",
        "--env",
        "hanoi",
        "--strategies",
        "random,r-cirl,batch,spirl-1",
        "--seeds",
        "4",
        "--summary",
        p,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("| r-cirl |"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let s = &v["experiments"][0]["strategies"];
    assert_eq!(s[1]["strategy"], "r-cirl");
    assert_eq!(s[1]["baseline"], "random");
    assert!(s[1]["p_value"].as_f64().is_some());
    assert_eq!(s[3]["baseline"], "batch");
    assert_eq!(
        s[0]["feature_error_curve_mean"].as_array().unwrap().len(),
        82
    );
    let leftovers: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "no temporary file is left: {leftovers:?}"
    );
    assert!(Path::new(&path).exists());
}

#[test]
fn every_subcommand_has_help_with_an_example() {
    for sub in [
        vec!["experiment"],
        vec!["paper"],
        vec!["mdp", "export"],
        vec!["mdp", "solve"],
        vec!["bench"],
        vec!["check"],
    ] {
        let mut args = sub.clone();
        args.push("--help");
        let out = ilirl(&args);
        assert!(out.status.success());
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Example:"),
            "{sub:?}"
        );
    }
}

#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(["mdp", "export", "grid1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 16];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout); // like `| head -c 16`
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?} {err}", out.status);
}
