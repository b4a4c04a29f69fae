//! `ilirl sweep --out`: the atlas recording read back, against the atlas JSON, against
//! `ilirl experiment`'s summary of the same cell, through `ilirl check`; an unwritable `--out`
//! refused before any work.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Output;

use ilirl_record::read::{Checksum, RrdScalars};

use crate::common::{ilirl, tempdir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const STRATEGIES: &str = "random,r-cirl,anti-r,batch,spirl-0.1";

/// Four cells: two environments (the columns) by two optimisers (the rows).
const SPEC: &str = "seeds = 3\nseed = 3\n\
    strategies = [\"random\", \"r-cirl\", \"anti-r\", \"batch\", \"spirl-0.1\"]\n\
    [axes]\nenv = [\"hanoi\", \"grid1\"]\noptimizer = [\"sgd\", \"adam\"]\n";

/// Run the sweep with `--summary` and `--out`; the atlas JSON.
fn sweep(dir: &Path, name: &str, threads: &str) -> serde_json::Value {
    let spec = dir.join("s.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let json = dir.join(format!("{name}.json"));
    let rrd = dir.join(format!("{name}.rrd"));
    let out = ilirl(&[
        "sweep",
        s(&spec),
        "--threads",
        threads,
        "--summary",
        s(&json),
        "--out",
        s(&rrd),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("recording written to"),
        "{}",
        stderr(&out)
    );
    serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap()
}

/// The entity name of a cell of [`SPEC`]: its values in axis order.
fn key(cell: &serde_json::Value) -> String {
    format!(
        "{}_{}",
        cell["axes"]["env"].as_str().unwrap(),
        cell["axes"]["optimizer"].as_str().unwrap()
    )
}

fn claim_key(name: &str) -> String {
    name.replace(" < ", "_lt_")
        .replace(" > ", "_gt_")
        .replace(' ', "_")
        .replace(['(', ')'], "")
}

#[test]
fn every_cells_curves_and_claims_are_recorded_as_the_atlas_json_has_them() {
    let dir = tempdir().unwrap();
    let atlas = sweep(dir.path(), "a", "2");
    let rrd = RrdScalars::open(&dir.path().join("a.rrd")).unwrap();
    assert!(matches!(
        rrd.integrity().checksum,
        Checksum::Verified { .. }
    ));
    let cells = atlas["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    let mut claims_seen = 0;
    for cell in cells {
        let k = key(cell);
        for (strategy, result) in cell["results"].as_object().unwrap() {
            let path = format!("cells/{k}/feature_error/{strategy}");
            let curve = rrd.series(&path).unwrap();
            assert!(!curve.is_empty(), "{path} is missing: {:?}", rrd.paths());
            let steps: Vec<i64> = curve.iter().map(|&(t, _)| t).collect();
            assert_eq!(steps, (0..curve.len() as i64).collect::<Vec<_>>(), "{path}");
            let steps_mean = result["steps_mean"].as_f64().unwrap();
            if strategy.starts_with("spirl") {
                // SPIRL may finish early; the mean curve runs to the longest seed's end.
                assert!(curve.len() as f64 >= steps_mean + 1.0, "{path}");
            } else {
                assert_eq!(curve.len() as f64, steps_mean + 1.0, "{path}");
            }
            let last = curve.last().unwrap().1;
            let want = result["final_feature_error_mean"].as_f64().unwrap();
            assert!(
                (last - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{path}: last {last} vs final mean {want}"
            );
        }
        for (name, claim) in cell["claims"].as_object().unwrap() {
            let base = format!("claims/{}/{k}", claim_key(name));
            let value = |what: &str| {
                let v = rrd.series(&format!("{base}/{what}")).unwrap();
                assert_eq!(v.len(), 1, "{base}/{what}: {:?}", rrd.paths());
                v[0]
            };
            assert_eq!(value("ratio"), (0, claim["ratio"].as_f64().unwrap()));
            assert_eq!(value("p_holm"), (0, claim["p_holm"].as_f64().unwrap()));
            let holds = if claim["holds"].as_bool().unwrap() {
                1.0
            } else {
                0.0
            };
            assert_eq!(value("holds"), (0, holds));
            claims_seen += 1;
        }
    }
    assert_eq!(claims_seen, atlas["holm_tests"].as_u64().unwrap() as usize);
    assert!(
        claims_seen >= 4 * 4,
        "r-cirl, spirl (twice) and anti-r claims in every cell"
    );

    // The same spec at another thread count records the same values.
    let again = sweep(dir.path(), "b", "1");
    assert_eq!(again, atlas);
    let other = RrdScalars::open(&dir.path().join("b.rrd")).unwrap();
    let series: BTreeMap<_, _> = rrd.all_series().unwrap();
    assert_eq!(other.all_series().unwrap(), series);
}

#[test]
fn a_cells_curves_are_the_experiment_commands_and_ilirl_check_reads_them() {
    let dir = tempdir().unwrap();
    let atlas = sweep(dir.path(), "a", "2");
    let rrd_path = dir.path().join("a.rrd");
    let summary = dir.path().join("e.json");
    // Cell 0 (env=hanoi optimizer=sgd) is the experiment command's defaults.
    let out = ilirl(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "3",
        "--seed",
        "3",
        "--strategies",
        STRATEGIES,
        "--summary",
        s(&summary),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let exp: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(key(&atlas["cells"][0]), "hanoi_sgd");
    let rrd = RrdScalars::open(&rrd_path).unwrap();
    let mut expectations = Vec::new();
    for st in exp["experiments"][0]["strategies"].as_array().unwrap() {
        let name = st["strategy"].as_str().unwrap();
        let want: Vec<f64> = st["feature_error_curve_mean"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let path = format!("cells/hanoi_sgd/feature_error/{name}");
        let got: Vec<f64> = rrd.series(&path).unwrap().iter().map(|&(_, v)| v).collect();
        assert_eq!(got, want, "{path}");
        expectations.push(format!("first({path}) == {:?}", want[0]));
        expectations.push(format!("last({path}) == {:?}", want[want.len() - 1]));
    }
    let ratio = atlas["cells"][0]["claims"]["r-cirl < random"]["ratio"]
        .as_f64()
        .unwrap();
    expectations.push(format!(
        "last(claims/r-cirl_lt_random/hanoi_sgd/ratio) == {ratio:?}"
    ));
    let mut args = vec!["check".to_string(), s(&rrd_path).to_string()];
    for e in &expectations {
        args.extend(["--expect".to_string(), e.clone()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = ilirl(&args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    // And a false one fails.
    let out = ilirl(&[
        "check",
        s(&rrd_path),
        "--expect",
        &format!("last(claims/r-cirl_lt_random/hanoi_sgd/ratio) != {ratio:?}"),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
}

#[test]
fn an_unwritable_out_fails_before_any_work_and_leaves_no_file() {
    let dir = tempdir().unwrap();
    let spec = dir.path().join("s.toml");
    // Far more work than the test would wait for, had it started.
    std::fs::write(
        &spec,
        SPEC.replace("seeds = 3", "seeds = 5000")
            .replace("\"grid1\"", "\"grid1\", \"grid2\", \"grid3\""),
    )
    .unwrap();
    let blocker = dir.path().join("blocker");
    std::fs::write(&blocker, "a file, not a directory").unwrap();
    let json = dir.path().join("atlas.json");
    for out_path in [blocker.join("atlas.rrd"), dir.path().to_path_buf()] {
        let started = std::time::Instant::now();
        let out = ilirl(&[
            "sweep",
            s(&spec),
            "--summary",
            s(&json),
            "--out",
            s(&out_path),
        ]);
        let e = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{e}");
        assert!(e.contains(s(&out_path)), "the error names the file: {e}");
        assert!(!e.contains("training runs"), "no work was announced: {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(out.stdout.is_empty(), "no atlas was printed");
        assert!(
            started.elapsed().as_secs() < 20,
            "it stopped before the work"
        );
        assert!(!json.exists(), "no summary was written");
    }
    assert!(!blocker.join("atlas.rrd").exists());
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["blocker", "s.toml"],
        "no partial file is left behind"
    );
}
