//! Sharded sweeps: each shard's part, joined by `ilirl merge`, gives the unsharded run's
//! summary byte for byte; mixed, missing and repeated parts are refused.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{ilirl, tempdir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run_ok(args: &[&str]) -> Output {
    let out = ilirl(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const EXPERIMENT: [&str; 6] = [
    "experiment",
    "--env",
    "hanoi",
    "--strategies",
    "random,r-cirl,spirl-0.1,batch",
    "--seeds",
];

/// The parts of `experiment ... --seeds 7` in `n` shards, written under `dir`.
fn experiment_parts(dir: &Path, n: usize, extra: &[&str]) -> Vec<PathBuf> {
    (0..n)
        .map(|k| {
            let part = dir.join(format!("part-{k}.json"));
            let shard = format!("{k}/{n}");
            let mut args: Vec<&str> = EXPERIMENT.to_vec();
            args.extend(["7", "--shard", &shard, "--summary", s(&part)]);
            args.extend(extra);
            let out = run_ok(&args);
            assert!(
                stderr(&out).contains(&format!("shard {k}/{n}: seeds")),
                "{}",
                stderr(&out)
            );
            // A shard prints no table: its statistics are not the sweep's.
            assert!(out.stdout.is_empty());
            part
        })
        .collect()
}

#[test]
fn merged_experiment_shards_give_the_unsharded_summary_byte_for_byte() {
    let dir = tempdir().unwrap();
    let full = dir.path().join("full.json");
    let mut args: Vec<&str> = EXPERIMENT.to_vec();
    args.extend(["7", "--summary", s(&full)]);
    let unsharded = run_ok(&args);
    let mut parts = experiment_parts(dir.path(), 3, &[]);
    // Any order of the part files.
    parts.reverse();
    let merged = dir.path().join("merged.json");
    let mut margs = vec!["merge"];
    margs.extend(parts.iter().map(|p| s(p)));
    margs.extend(["--summary", s(&merged)]);
    let out = run_ok(&margs);
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    // The printed table too.
    assert_eq!(out.stdout, unsharded.stdout);
}

#[test]
fn merged_paper_shards_give_the_unsharded_summary_and_recording_curves() {
    let dir = tempdir().unwrap();
    let base = ["paper", "--seeds", "5", "--envs", "hanoi"];
    let full = dir.path().join("full.json");
    let full_rrd = dir.path().join("full.rrd");
    let mut args = base.to_vec();
    args.extend(["--summary", s(&full), "--out", s(&full_rrd)]);
    let unsharded = run_ok(&args);
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.path().join(format!("p{k}.json"));
        let rrd = dir.path().join(format!("p{k}.rrd"));
        let shard = format!("{k}/2");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard, "--summary", s(&part), "--out", s(&rrd)]);
        run_ok(&args);
        assert!(rrd.exists(), "a shard writes its own recording");
        parts.push(part);
    }
    let merged = dir.path().join("merged.json");
    let merged_rrd = dir.path().join("merged.rrd");
    let out = run_ok(&[
        "merge",
        s(&parts[0]),
        s(&parts[1]),
        "--summary",
        s(&merged),
        "--out",
        s(&merged_rrd),
    ]);
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    assert_eq!(out.stdout, unsharded.stdout);
    // The merged recording carries the unsharded run's mean curves and finals.
    let list = |rrd: &Path| {
        let out = run_ok(&["check", s(rrd), "--list"]);
        String::from_utf8(out.stdout).unwrap()
    };
    assert_eq!(list(&full_rrd), list(&merged_rrd));
    for path in [
        "hanoi/metrics/r-cirl/feature_error",
        "hanoi/final/spirl-0.01/baseline_feature_error_mean",
    ] {
        let a = run_ok(&[
            "check",
            s(&full_rrd),
            "--expect",
            &format!("last({path}) > 0"),
        ]);
        let b = run_ok(&[
            "check",
            s(&merged_rrd),
            "--expect",
            &format!("last({path}) > 0"),
        ]);
        assert_eq!(a.stdout, b.stdout, "{path}");
    }
}

#[test]
fn merge_refuses_missing_repeated_and_foreign_parts_and_writes_nothing() {
    let dir = tempdir().unwrap();
    let parts = experiment_parts(dir.path(), 3, &[]);
    let merged = dir.path().join("merged.json");
    let refused = |args: Vec<&str>, needles: &[&str]| {
        let mut margs = vec!["merge"];
        margs.extend(args);
        margs.extend(["--summary", s(&merged)]);
        let out = ilirl(&margs);
        assert_eq!(out.status.code(), Some(2), "{margs:?}: {}", stderr(&out));
        for n in needles {
            assert!(
                stderr(&out).contains(n),
                "expected {n:?} in {}",
                stderr(&out)
            );
        }
        assert!(!stderr(&out).contains("panicked"));
        assert!(!merged.exists(), "nothing is written on a refused merge");
    };
    refused(
        vec![s(&parts[0]), s(&parts[2])],
        &["missing shard 1 of 3", "part-0.json", "part-2.json"],
    );
    refused(
        vec![s(&parts[0]), s(&parts[1]), s(&parts[1]), s(&parts[2])],
        &["shard 1 appears twice", "part-1.json"],
    );
    // A part of another run (another run seed).
    let other_dir = dir.path().join("other");
    std::fs::create_dir_all(&other_dir).unwrap();
    let other = experiment_parts(&other_dir, 3, &["--seed", "9"]);
    refused(
        vec![s(&parts[0]), s(&other[1]), s(&parts[2])],
        &["different sweeps", "--seed 0 vs 9", "part-1.json"],
    );
    let garbage = dir.path().join("garbage.json");
    std::fs::write(&garbage, "{\"format\": \"ilirl-part/1\"").unwrap();
    refused(
        vec![s(&garbage)],
        &["garbage.json", "not an ilirl part file"],
    );
}

#[test]
fn a_failed_shard_is_rerun_alone_and_the_merge_then_succeeds() {
    let dir = tempdir().unwrap();
    let full = dir.path().join("full.json");
    let mut args: Vec<&str> = EXPERIMENT.to_vec();
    args.extend(["7", "--summary", s(&full)]);
    run_ok(&args);
    let parts = experiment_parts(dir.path(), 2, &[]);
    // Shard 1 "failed": its part is gone; the merge says which shard to rerun.
    std::fs::remove_file(&parts[1]).unwrap();
    let merged = dir.path().join("merged.json");
    let out = ilirl(&["merge", s(&parts[0]), "--summary", s(&merged)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("missing shard 1 of 2"),
        "{}",
        stderr(&out)
    );
    let mut again: Vec<&str> = EXPERIMENT.to_vec();
    again.extend(["7", "--shard", "1/2", "--summary", s(&parts[1])]);
    run_ok(&again);
    run_ok(&["merge", s(&parts[0]), s(&parts[1]), "--summary", s(&merged)]);
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
}

#[test]
fn bad_shard_arguments_exit_2_before_any_work() {
    for bad in ["3/3", "1/0", "x", "2/1"] {
        let out = ilirl(&[
            "experiment",
            "--env",
            "hanoi",
            "--seeds",
            "2",
            "--shard",
            bad,
        ]);
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", stderr(&out));
        assert!(stderr(&out).contains("--shard"), "{bad}: {}", stderr(&out));
    }
}

#[test]
fn merged_robot_shards_give_the_unsharded_summary_byte_for_byte() {
    let dir = tempdir().unwrap();
    let mcap = dir.path().join("d.mcap");
    run_ok(&[
        "simulate",
        "--demos",
        "4",
        "--explorations",
        "2",
        "--out",
        s(&mcap),
    ]);
    let base = [
        "robot",
        "--recordings",
        s(&mcap),
        "--components",
        "8",
        "--seeds",
        "3",
    ];
    let full = dir.path().join("full.json");
    let rrd = dir.path().join("full.rrd");
    let mut args = base.to_vec();
    args.extend(["--summary", s(&full), "--out", s(&rrd)]);
    run_ok(&args);
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.path().join(format!("r{k}.json"));
        let shard = format!("{k}/2");
        let mut args = base.to_vec();
        args.extend(["--shard", &shard, "--summary", s(&part)]);
        run_ok(&args);
        parts.push(part);
    }
    let merged = dir.path().join("merged.json");
    run_ok(&["merge", s(&parts[1]), s(&parts[0]), "--summary", s(&merged)]);
    assert_eq!(
        std::fs::read(&full).unwrap(),
        std::fs::read(&merged).unwrap()
    );
    let out = ilirl(&[
        "merge",
        s(&parts[0]),
        s(&parts[1]),
        "--out",
        s(&dir.path().join("m.rrd")),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--out"), "{}", stderr(&out));
}

/// A part file as JSON.
fn part_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn write_json(path: &Path, v: &serde_json::Value) {
    std::fs::write(path, serde_json::to_vec(v).unwrap()).unwrap();
}

/// `merge PARTS --summary` (and `--out`) of hostile parts: exit 2 naming `needles`, no panic,
/// nothing written.
fn refused_merge(dir: &Path, parts: &[&Path], out: bool, needles: &[&str]) {
    let merged = dir.join("merged.json");
    let rrd = dir.join("merged.rrd");
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| s(p)));
    args.extend(["--summary", s(&merged)]);
    if out {
        args.extend(["--out", s(&rrd)]);
    }
    let o = ilirl(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    for n in needles {
        assert!(e.contains(n), "{args:?}: expected {n:?} in {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
    assert!(!merged.exists() && !rrd.exists(), "nothing is written: {e}");
}

#[test]
fn a_part_with_a_huge_shard_or_seed_count_exits_2_naming_it_without_a_panic() {
    let dir = tempdir().unwrap();
    let parts = experiment_parts(dir.path(), 1, &[]);
    let v = part_json(&parts[0]);
    let with_histories = |v: &mut serde_json::Value, n: usize| {
        for runs in v["experiments"][0]["runs"].as_array_mut().unwrap() {
            runs["histories"].as_array_mut().unwrap().truncate(n);
        }
    };
    // 2^61 shards (a vector of one slot per shard would not fit in memory): shard 0 holds no
    // seed of the 7, and the other 2^61 - 1 shards are missing.
    let mut shards = v.clone();
    shards["fingerprint"]["shards"] = serde_json::json!(1u64 << 61);
    shards["seed_range"] = serde_json::json!([0, 0]);
    with_histories(&mut shards, 0);
    let tiny = dir.path().join("tiny-shards.json");
    write_json(&tiny, &shards);
    refused_merge(
        dir.path(),
        &[&tiny],
        false,
        &[
            "tiny-shards.json",
            "missing shards 1, 2, 3",
            "2305843009213693951 in all",
        ],
    );
    // 2^62 seeds in 2^61 shards: shard 0 holds seeds 0 and 1; the seed count is refused as
    // the commands refuse it (the results' memory limit), before any history is gathered.
    let mut seeds = shards.clone();
    seeds["fingerprint"]["seeds"] = serde_json::json!(1u64 << 62);
    seeds["seed_range"] = serde_json::json!([0, 2]);
    seeds["experiments"] = v["experiments"].clone();
    with_histories(&mut seeds, 2);
    let huge = dir.path().join("huge-seeds.json");
    write_json(&huge, &seeds);
    refused_merge(
        dir.path(),
        &[&huge],
        false,
        &["huge-seeds.json", "--seeds 4611686018427387904", "limit"],
    );
    // No shard at all.
    let mut zero = v.clone();
    zero["fingerprint"]["shards"] = serde_json::json!(0);
    let none = dir.path().join("zero-shards.json");
    write_json(&none, &zero);
    refused_merge(
        dir.path(),
        &[&none],
        false,
        &["zero-shards.json", "shard 0 of 0 does not exist"],
    );
}

#[test]
fn hostile_history_contents_exit_2_naming_the_part_without_a_panic() {
    let dir = tempdir().unwrap();
    let rrd = dir.path().join("shard.rrd");
    let parts = experiment_parts(dir.path(), 2, &["--out", s(&rrd)]);
    let good = [part_json(&parts[0]), part_json(&parts[1])];
    // The unmodified parts merge, with the recording.
    run_ok(&[
        "merge",
        s(&parts[0]),
        s(&parts[1]),
        "--summary",
        s(&dir.path().join("ok.json")),
        "--out",
        s(&dir.path().join("ok.rrd")),
    ]);
    // (part, strategy: random r-cirl spirl-0.1 batch, history, change, expected message)
    type Change = fn(&mut serde_json::Value);
    let cases: [(usize, usize, usize, Change, &[&str]); 6] = [
        // Part 1 holds seed indices 3..6: a demonstration index past Hanoi's pool.
        (
            1,
            1,
            0,
            |h| h["taken"][0][0] = serde_json::json!(100_000),
            &["r-cirl, seed index 3: step 0 took demonstration 100000, not one of the"],
        ),
        (
            1,
            2,
            1,
            |h| h["taken"][0] = serde_json::json!([0, usize::MAX]),
            &["spirl-0.1, seed index 4: step 0 took demonstration 18446744073709551615"],
        ),
        // Seed index 1 keeps no weights; its final weights have a feature too few.
        (
            0,
            0,
            1,
            |h| {
                h["final_weights"].as_array_mut().unwrap().pop();
            },
            &["random, seed index 1: final weights of", "features"],
        ),
        // Seed index 0's w_t (the recording's learned reward).
        (
            0,
            3,
            0,
            |h| {
                for w in h["weights"].as_array_mut().unwrap() {
                    w.as_array_mut().unwrap().push(serde_json::json!(0.5));
                }
                h["final_weights"]
                    .as_array_mut()
                    .unwrap()
                    .push(serde_json::json!(0.5));
            },
            &["batch, seed index 0: final weights of", "features"],
        ),
        (
            1,
            2,
            0,
            |h| {
                h["lambda"].as_array_mut().unwrap().pop();
            },
            &["spirl-0.1, seed index 3: ", "lambda values for"],
        ),
        (
            1,
            3,
            2,
            |h| {
                h["feature_error"].as_array_mut().unwrap().pop();
                h["reward_error"].as_array_mut().unwrap().pop();
            },
            &["batch, seed index 5: ", "feature errors for"],
        ),
    ];
    for (k, (part, strategy, history, change, needle)) in cases.into_iter().enumerate() {
        let mut v = good[part].clone();
        change(&mut v["experiments"][0]["runs"][strategy]["histories"][history]);
        let bad = dir.path().join(format!("bad-{k}.json"));
        write_json(&bad, &v);
        let mut given = [parts[0].as_path(), parts[1].as_path()];
        given[part] = &bad;
        let name = format!("bad-{k}.json");
        let mut needles = vec![name.as_str()];
        needles.extend(needle);
        refused_merge(dir.path(), &given, true, &needles);
    }
}
