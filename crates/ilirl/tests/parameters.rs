//! Bad numeric flags are refused at once, before any work: exit code 2, the flag named on
//! standard error, no panic. Each case is a regression test of the robustness issue (a hang,
//! a late refusal or an overflow panic). The binary is killed after [`HANG_GUARD`], a
//! generous bound that only catches a hang; no test asserts on speed otherwise.

use std::io::Read as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::tempdir;

/// Longer than any of these refusals can take on a busy machine; a run past it has hung.
const HANG_GUARD: Duration = Duration::from_secs(20);

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Run the binary in `dir` (so that default output paths land there), killing it at
/// [`HANG_GUARD`].
fn run_in(dir: &Path, args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ilirl"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain both pipes on threads so that a chatty child cannot block on a full pipe.
    let mut out_pipe = child.stdout.take().unwrap();
    let mut err_pipe = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out_pipe.read_to_string(&mut s);
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err_pipe.read_to_string(&mut s);
        s
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > HANG_GUARD {
            let _ = child.kill();
            let _ = child.wait();
            panic!("ilirl {args:?} still running after {HANG_GUARD:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Run {
        code: status.code(),
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// `args` exits 2 at once, naming `flag` (and `more`, if given) without a panic.
fn refused(args: &[&str], flag: &str, more: &[&str]) {
    let dir = tempdir().unwrap();
    let r = run_in(dir.path(), args);
    assert_eq!(r.code, Some(2), "ilirl {args:?}: {}", r.stderr);
    assert!(
        !r.stderr.contains("panicked"),
        "ilirl {args:?} panicked: {}",
        r.stderr
    );
    for needle in std::iter::once(&flag).chain(more) {
        assert!(
            r.stderr.contains(needle),
            "ilirl {args:?}: expected {needle:?} in {}",
            r.stderr
        );
    }
    // Refused before any work: nothing was simulated, trained or written.
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "ilirl {args:?} wrote files before refusing"
    );
}

#[test]
fn mc_rollouts_above_the_core_limit_are_refused_at_config_time() {
    refused(
        &[
            "experiment",
            "--mc-rollouts",
            "1000000000000",
            "--seeds",
            "1",
        ],
        "--mc-rollouts",
        &["1000000"],
    );
    refused(
        &["experiment", "--mc-rollouts", "1000001", "--seeds", "1"],
        "--mc-rollouts",
        &[],
    );
    // The paper's flag is checked whichever environments run (grid1 has no Monte-Carlo part).
    refused(
        &["paper", "--mc-rollouts", "1000000000000", "--envs", "grid1"],
        "--mc-rollouts",
        &[],
    );
    refused(&["paper", "--mc-rollouts", "0"], "--mc-rollouts", &[]);
}

#[test]
fn threads_out_of_range_are_refused_on_every_subcommand() {
    for command in ["experiment", "paper", "simulate", "robot"] {
        for n in ["20000", "0", "18446744073709551615"] {
            refused(&[command, "--threads", n], "--threads", &["1024"]);
        }
    }
}

#[test]
fn robot_seeds_that_overflow_are_refused_before_simulating() {
    refused(
        &["robot", "--seeds", "18446744073709551615"],
        "--seeds",
        &["GiB"],
    );
}

#[test]
fn robot_seeds_beyond_the_results_memory_are_refused_before_simulating() {
    refused(&["robot", "--seeds", "1000000000000"], "--seeds", &["GiB"]);
    refused(&["robot", "--seeds", "0"], "--seeds", &[]);
}

#[test]
fn robot_demos_out_of_range_are_refused_before_simulating() {
    refused(&["robot", "--demos", "0"], "--demos", &[]);
    refused(&["robot", "--demos", "1000000"], "--demos", &["10000"]);
}

#[test]
fn robot_components_out_of_range_are_refused_before_simulating() {
    refused(&["robot", "--components", "0"], "--components", &[]);
    refused(
        &["robot", "--components", "18446744073709551615"],
        "--components",
        &["400"],
    );
    // 401 components would need a 0.5 GB+ dense feature table after minutes of EM.
    refused(&["robot", "--components", "401"], "--components", &["400"]);
}

#[test]
fn simulate_episode_counts_out_of_range_are_refused() {
    refused(&["simulate", "--demos", "1000000"], "--demos", &["10000"]);
    refused(
        &["simulate", "--explorations", "18446744073709551615"],
        "--explorations",
        &["10000"],
    );
    refused(
        &["simulate", "--demos", "0", "--explorations", "0"],
        "--demos",
        &["--explorations"],
    );
}

#[test]
fn experiment_seeds_that_overflow_are_refused() {
    refused(
        &["experiment", "--seeds", "18446744073709551615"],
        "--seeds",
        &["GiB"],
    );
    refused(
        &["paper", "--seeds", "18446744073709551615"],
        "--seeds",
        &["GiB"],
    );
}

#[test]
fn paper_flags_are_checked_whichever_environments_run() {
    refused(&["paper", "--envs", "grid1,gird2"], "--envs", &["gird2"]);
    refused(&["paper", "--mc-slip", "1.5"], "--mc-slip", &[]);
    refused(&["paper", "--mc-slip", "NaN"], "--mc-slip", &[]);
}

#[test]
fn bench_runs_out_of_range_are_refused() {
    refused(&["bench", "--runs", "0"], "--runs", &[]);
    refused(
        &["bench", "--runs", "18446744073709551615"],
        "--runs",
        &["10000"],
    );
}

/// One state, one action, a self-loop: the smallest MDP file, with feature `phi` and
/// `horizon`.
fn tiny_mdp(dir: &Path, phi: &str, horizon: &str) -> String {
    let path = dir.join("tiny.json");
    std::fs::write(
        &path,
        format!(
            r#"{{"n_states":1,"n_actions":1,"gamma":0.9,"features":[[[{phi}]]],"transitions":[[0,0,0,1.0]],"start":[1.0],"horizon":{horizon}}}"#
        ),
    )
    .unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn mdp_solve_with_a_non_finite_feature_expectation_is_an_error() {
    let dir = tempdir().unwrap();
    // r = 1e308 * 1e-300 = 1e8 is fine, but mu = sum_t 0.9^t 1e308 overflows.
    let file = tiny_mdp(dir.path(), "1e308", "40");
    let r = run_in(dir.path(), &["mdp", "solve", &file, "--weights", "1e-300"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("feature expectation"), "{}", r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(!r.stdout.contains("null"), "{}", r.stdout);
    // Weights of 1e308: the reward itself overflows.
    let r = run_in(dir.path(), &["mdp", "solve", &file, "--weights", "1e308"]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(!r.stdout.contains("null"), "{}", r.stdout);
}

#[test]
fn mdp_solve_with_a_horizon_of_1e9_returns_and_names_its_method() {
    let dir = tempdir().unwrap();
    let file = tiny_mdp(dir.path(), "1.0", "1000000000");
    let r = run_in(dir.path(), &["mdp", "solve", &file, "--weights", "0.5"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.contains("solved by "), "{}", r.stderr);
    assert!(
        r.stderr.contains("newton (banded LU)") || r.stderr.contains("sweeps"),
        "{}",
        r.stderr
    );
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    // mu = sum_t 0.9^t = 10 over a horizon that never ends in f64.
    let mu = v["feature_expectation"][0].as_f64().unwrap();
    assert!((mu - 10.0).abs() < 1e-9, "{mu}");
}

#[test]
fn mdp_solve_bad_tol_is_refused_before_reading_the_file() {
    let dir = tempdir().unwrap();
    let r = run_in(
        dir.path(),
        &["mdp", "solve", "/nonexistent.json", "--tol", "0"],
    );
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("--tol"), "{}", r.stderr);
}

#[test]
fn spirl_names_print_their_lambda_step_compactly() {
    let dir = tempdir().unwrap();
    let r = run_in(
        dir.path(),
        &[
            "experiment",
            "--strategies",
            "spirl-1e-300,spirl-0.01,spirl-0.1,spirl-1",
            "--seeds",
            "1",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    for name in [
        "| spirl-1e-300 |",
        "| spirl-0.01 |",
        "| spirl-0.1 |",
        "| spirl-1 |",
    ] {
        assert!(r.stdout.contains(name), "{name} in {}", r.stdout);
    }
    assert!(!r.stdout.contains("0.00000000"), "{}", r.stdout);
}
