//! `ilirl sweep`: specs, cells, the claims atlas.

use std::path::Path;
use std::process::Output;

use crate::common::{ilirl, tempdir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SPEC: &str = "seeds = 4\nseed = 3\n\
    strategies = [\"random\", \"r-cirl\", \"anti-r\", \"batch\", \"spirl-0.1\"]\n\
    [axes]\nlearner_start = [\"minibatch\", \"global\"]\noptimizer = [\"sgd\", \"adam\"]\n\
    env = [\"hanoi\"]\n";

#[test]
fn a_sweep_is_bit_identical_at_one_and_two_threads() {
    let dir = tempdir().unwrap();
    let spec = dir.path().join("s.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let mut atlases = Vec::new();
    for threads in ["1", "2"] {
        let atlas = dir.path().join(format!("atlas-{threads}.json"));
        let out = ilirl(&[
            "sweep",
            s(&spec),
            "--threads",
            threads,
            "--summary",
            s(&atlas),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        atlases.push((std::fs::read(&atlas).unwrap(), out.stdout));
    }
    assert_eq!(atlases[0], atlases[1]);
    let doc: serde_json::Value = serde_json::from_slice(&atlases[0].0).unwrap();
    let cells = doc["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    assert_eq!(cells[1]["axes"]["optimizer"], "adam");
    let claim = &cells[0]["claims"]["r-cirl < random"];
    for key in ["mean_diff", "ratio", "ci", "p", "p_holm", "holds"] {
        assert!(!claim[key].is_null(), "{key} missing in {claim}");
    }
    assert_holm_corrected(&doc);
}

/// Every claim's `p_holm` is Holm's step-down correction of its `p` over all the atlas's
/// claims (m = `holm_tests`, the number of claims): with the p values sorted ascending,
/// p_holm of the k-th (from 0) is the running maximum of min(1, (m - k) p). A p that is not
/// a number (JSON null) sorts last and keeps no p_holm.
fn assert_holm_corrected(doc: &serde_json::Value) {
    let claims: Vec<&serde_json::Value> = doc["cells"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|c| c["claims"].as_object().unwrap().values())
        .collect();
    let m = doc["holm_tests"].as_u64().unwrap() as usize;
    assert_eq!(m, claims.len(), "holm_tests is the number of claims");
    assert!(m > 1, "a correction over {m} claims tests nothing");
    let mut by_p: Vec<(f64, Option<f64>)> = Vec::new();
    for c in &claims {
        match c["p"].as_f64() {
            Some(p) => by_p.push((p, c["p_holm"].as_f64())),
            None => assert!(c["p_holm"].is_null(), "p is not a number: {c}"),
        }
    }
    by_p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut running = 0.0_f64;
    let mut corrected = 0;
    for (k, (p, p_holm)) in by_p.iter().enumerate() {
        running = running.max(((m - k) as f64 * p).min(1.0));
        let got = p_holm.unwrap_or_else(|| panic!("p {p} without p_holm"));
        assert!(
            (got - running).abs() <= 1e-12 * running.abs(),
            "claim {k} of {m} by p: p {p}, p_holm {got}, Holm's {running}"
        );
        corrected += usize::from(got > *p);
    }
    // The correction changed something (not p_holm = p left as the claims start).
    assert!(corrected > 0, "no p_holm above its p: {by_p:?}");
}

#[test]
fn a_default_cell_is_the_experiment_command() {
    let dir = tempdir().unwrap();
    let spec = dir.path().join("s.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let atlas = dir.path().join("atlas.json");
    let out = ilirl(&["sweep", s(&spec), "--summary", s(&atlas)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = dir.path().join("e.json");
    let out = ilirl(&[
        "experiment",
        "--env",
        "hanoi",
        "--seeds",
        "4",
        "--seed",
        "3",
        "--strategies",
        "random,r-cirl,anti-r,batch,spirl-0.1",
        "--summary",
        s(&summary),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let atlas: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&atlas).unwrap()).unwrap();
    let exp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    // Cell 0: learner_start=minibatch, optimizer=sgd (1/t): the paper's defaults.
    let cell = &atlas["cells"][0];
    for st in exp["experiments"][0]["strategies"].as_array().unwrap() {
        let name = st["strategy"].as_str().unwrap();
        assert_eq!(
            cell["results"][name]["final_feature_error_mean"], st["final_feature_error_mean"],
            "{name}"
        );
    }
}

#[test]
fn spec_errors_exit_2_naming_the_file_the_key_and_the_line() {
    let dir = tempdir().unwrap();
    let atlas = dir.path().join("atlas.json");
    for (text, needles) in [
        (
            "seeds = 2\ncolour = 1\n",
            vec!["bad.toml", "line 2", "colour"],
        ),
        (
            "[axes]\noptimizer = [\"adamw\"]\n",
            vec!["bad.toml", "line 2", "optimizer"],
        ),
        (
            "[axes]\nenv = []\n",
            vec!["bad.toml", "line 2", "env", "empty"],
        ),
        (
            "seeds = 2\n[axes]\nfeatures = [\"onehot\"]\nenv = [\"hanoi\"]\n",
            vec!["features"],
        ),
        ("not toml = = 1\n", vec!["bad.toml", "line 1"]),
    ] {
        let spec = dir.path().join("bad.toml");
        std::fs::write(&spec, text).unwrap();
        let out = ilirl(&["sweep", s(&spec), "--summary", s(&atlas)]);
        assert_eq!(out.status.code(), Some(2), "{text:?}: {}", stderr(&out));
        for n in needles {
            assert!(
                stderr(&out).contains(n),
                "{text:?}: expected {n:?} in {}",
                stderr(&out)
            );
        }
        assert!(!stderr(&out).contains("panicked"));
        assert!(!atlas.exists(), "nothing is written on a bad spec");
    }
    let out = ilirl(&["sweep", "/nonexistent/spec.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("/nonexistent/spec.toml"));
}

/// Final feature-error means of a summary JSON, per experiment and strategy.
fn feature_means(summary: &Path) -> Vec<(String, String, f64)> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    let mut out = Vec::new();
    for e in v["experiments"].as_array().unwrap() {
        for st in e["strategies"].as_array().unwrap() {
            out.push((
                e["env"].as_str().unwrap().to_string(),
                st["strategy"].as_str().unwrap().to_string(),
                st["final_feature_error_mean"].as_f64().unwrap(),
            ));
        }
    }
    out
}

#[test]
fn paper_under_a_specs_choices_is_the_sweeps_cell_and_merges_from_shards() {
    let dir = tempdir().unwrap();
    let choices = "normalise = \"discount\"\nexpert = \"soft\"\noptimizer = \"adam\"\n\
                   learner_start = \"global\"\nfeatures = \"onehot\"\n";
    let spec = dir.path().join("choices.toml");
    std::fs::write(&spec, choices).unwrap();
    let paper = dir.path().join("paper.json");
    let out = ilirl(&[
        "paper",
        "--seeds",
        "3",
        "--envs",
        "grid1,hanoi",
        "--spec",
        s(&spec),
        "--summary",
        s(&paper),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Fit to the paper's tables"));
    // The same choices as a sweep over grid1 (features = onehot) and hanoi (its own
    // features): the same numbers, cell by cell.
    let sweep_spec = dir.path().join("sweep.toml");
    let strategies = "strategies = [\"random\", \"r-cirl\", \"p-cirl\", \"anti-r\", \"anti-p\", \
                      \"batch\", \"spirl-0.01\", \"spirl-0.1\", \"spirl-1\"]\nseeds = 3\n";
    for (env, features) in [("grid1", "features = \"onehot\"\n"), ("hanoi", "")] {
        let text = format!(
            "{strategies}env = \"{env}\"\n{features}{}",
            choices.replace("features = \"onehot\"\n", "")
        );
        std::fs::write(&sweep_spec, text).unwrap();
        let atlas = dir.path().join("atlas.json");
        let out = ilirl(&["sweep", s(&sweep_spec), "--summary", s(&atlas)]);
        assert!(out.status.success(), "{}", stderr(&out));
        let a: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&atlas).unwrap()).unwrap();
        let mut compared = 0;
        for (e, strategy, mean) in feature_means(&paper).iter().filter(|(e, _, _)| e == env) {
            let cell = &a["cells"][0]["results"][strategy]["final_feature_error_mean"];
            assert_eq!(cell.as_f64(), Some(*mean), "{e} {strategy}");
            compared += 1;
        }
        assert!(compared > 0, "no {env} experiment in the paper's summary");
    }
    // Sharded and merged: the parts carry the choices.
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.path().join(format!("part{k}.json"));
        let shard = format!("{k}/2");
        let out = ilirl(&[
            "paper",
            "--seeds",
            "3",
            "--envs",
            "grid1,hanoi",
            "--spec",
            s(&spec),
            "--shard",
            &shard,
            "--summary",
            s(&part),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        parts.push(part);
    }
    let merged = dir.path().join("merged.json");
    let out = ilirl(&["merge", s(&parts[0]), s(&parts[1]), "--summary", s(&merged)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        std::fs::read(&paper).unwrap()
    );
}

#[test]
fn paper_refuses_a_spec_that_sweeps_or_sets_the_tables_own_settings() {
    let dir = tempdir().unwrap();
    let spec = dir.path().join("bad.toml");
    for (text, needle) in [
        ("[axes]\noptimizer = [\"sgd\", \"adam\"]\n", "sweeps"),
        ("env = \"grid2\"\n", "env"),
        ("suboptimal = 0.1\n", "suboptimal"),
        ("optimizer = \"adamw\"\n", "line 1"),
    ] {
        std::fs::write(&spec, text).unwrap();
        let out = ilirl(&["paper", "--seeds", "2", "--spec", s(&spec)]);
        assert_eq!(out.status.code(), Some(2), "{text:?}: {}", stderr(&out));
        let e = stderr(&out);
        assert!(
            e.contains("bad.toml") && e.contains(needle),
            "{text:?}: {e}"
        );
        assert!(!e.contains("training runs"), "{text:?}: {e}");
    }
}
