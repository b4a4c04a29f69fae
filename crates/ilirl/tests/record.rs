use std::process::Output;

use ilirl_record::read::RrdScalars;

use crate::common::ilirl;

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

fn record(dir: &std::path::Path, name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let rrd = dir.join(format!("{name}.rrd"));
    let json = dir.join(format!("{name}.json"));
    let out = ilirl(&[
        "experiment",
        "--env",
        "hanoi",
        "--strategies",
        "random,r-cirl,spirl-0.1,batch",
        "--seeds",
        "3",
        "--out",
        rrd.to_str().unwrap(),
        "--summary",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    (rrd, json)
}

#[test]
fn recordings_hold_the_summary_curves_and_check_gates_on_them() {
    let dir = crate::common::tempdir().unwrap();
    let (rrd, json) = record(dir.path(), "a");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        2,
        "only the recording and the summary: {leftovers:?}"
    );

    let scalars = RrdScalars::open(&rrd).unwrap();
    for p in [
        "metrics/r-cirl/feature_error",
        "seeds/random/002/reward_error",
        "bands/batch/feature_error/upper",
        "spirl/spirl-0.1/lambda",
        "final/spirl-0.1/baseline_feature_error_mean",
    ] {
        assert!(
            scalars.paths().iter().any(|x| x == p),
            "{p} missing from {:?}",
            &scalars.paths()[..10]
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for s in summary["experiments"][0]["strategies"].as_array().unwrap() {
        let name = s["strategy"].as_str().unwrap();
        let logged: Vec<f64> = scalars
            .series(&format!("metrics/{name}/feature_error"))
            .unwrap()
            .into_iter()
            .map(|(_, v)| v)
            .collect();
        let expected: Vec<f64> = s["feature_error_curve_mean"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(logged, expected, "{name}");
    }

    let r = rrd.to_str().unwrap();
    let pass = ilirl(&[
        "check",
        r,
        "--expect",
        "last(metrics/r-cirl/feature_error) < first(metrics/r-cirl/feature_error)",
        "--expect",
        "min(metrics/batch/feature_error) >= 0",
    ]);
    assert_eq!(pass.status.code(), Some(0), "{}", text(&pass));
    assert!(text(&pass).contains("2 passed, 0 failed"));
    let fail = ilirl(&[
        "check",
        r,
        "--expect",
        "last(metrics/random/feature_error) > 1000",
    ]);
    assert_eq!(fail.status.code(), Some(1), "{}", text(&fail));
    let typo = ilirl(&[
        "check",
        r,
        "--expect",
        "last(metrics/rcirl/feature_error) < 1",
    ]);
    assert_eq!(typo.status.code(), Some(2));
    assert!(
        text(&typo).contains("metrics/r-cirl/feature_error"),
        "suggests the closest path: {}",
        text(&typo)
    );
    let bad = ilirl(&[
        "check",
        r,
        "--expect",
        "median(metrics/random/feature_error) < 1",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let list = ilirl(&["check", r, "--list"]);
    assert!(list.status.success() && text(&list).contains("metrics/random/feature_error"));
    let garbage = dir.path().join("garbage.rrd");
    std::fs::write(&garbage, b"not a recording at all").unwrap();
    let broken = ilirl(&["check", garbage.to_str().unwrap(), "--list"]);
    assert_eq!(broken.status.code(), Some(2));
    assert!(
        text(&broken).contains("garbage.rrd") && !text(&broken).contains("panicked"),
        "{}",
        text(&broken)
    );
}

#[test]
fn same_seed_same_recorded_numbers() {
    let dir = crate::common::tempdir().unwrap();
    let (a, _) = record(dir.path(), "a");
    let (b, _) = record(dir.path(), "b");
    let (a, b) = (RrdScalars::open(&a).unwrap(), RrdScalars::open(&b).unwrap());
    assert_eq!(a.paths(), b.paths());
    assert_eq!(a.all_series().unwrap(), b.all_series().unwrap());
}
