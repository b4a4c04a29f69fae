//! A user's own MDP: `ilirl experiment --env FILE.json` and `env = "FILE.json"` in specs.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::{ilirl, tempdir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The shipped example, `examples/corridor.json`.
fn corridor() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/corridor.json")
}

fn summary(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn finals(v: &serde_json::Value, key: &str) -> Vec<(String, f64)> {
    v["experiments"][0]["strategies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["strategy"].as_str().unwrap().to_string(),
                x[key].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_example_mdp_runs_with_sampled_demonstrations() {
    let dir = tempdir().unwrap();
    let out_json = dir.path().join("corridor.json");
    let out = ilirl(&[
        "experiment",
        "--env",
        s(&corridor()),
        "--strategies",
        "random,r-cirl,p-cirl,anti-r,batch,spirl-0.1",
        "--seeds",
        "6",
        "--summary",
        s(&out_json),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v = summary(&out_json);
    let e = &v["experiments"][0];
    assert!(e["env"].as_str().unwrap().ends_with("corridor.json"), "{e}");
    // One demonstration per cell of positive start probability: all 12; the file's horizon.
    assert_eq!(e["n_demos"], 12);
    assert_eq!(e["horizon"], 15);
    for (name, err) in finals(&v, "final_feature_error_mean") {
        assert!(err.is_finite() && err > 0.0, "{name}: {err}");
    }
}

#[test]
fn an_exported_environment_run_from_its_file_matches_the_built_in_one() {
    // `mdp export` writes grid 1 with w* and its demonstrations; the file's task measures the
    // errors against the demonstrations' mean, which for the deterministic expert from the
    // same starts is the built-in task's mu_pi* up to rounding.
    let dir = tempdir().unwrap();
    let file = dir.path().join("grid1.json");
    let out = ilirl(&["mdp", "export", "grid1", "--out", s(&file)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut results = Vec::new();
    for env in ["grid1", s(&file)] {
        let json = dir.path().join("summary.json");
        let out = ilirl(&[
            "experiment",
            "--env",
            env,
            "--strategies",
            "random,r-cirl,batch",
            "--seeds",
            "3",
            "--summary",
            s(&json),
        ]);
        assert!(out.status.success(), "{env}: {}", stderr(&out));
        let v = summary(&json);
        results.push((
            finals(&v, "final_feature_error_mean"),
            finals(&v, "final_reward_error_mean"),
        ));
    }
    for (built_in, file) in [
        (&results[0].0, &results[1].0),
        (&results[0].1, &results[1].1),
    ] {
        assert_eq!(built_in.len(), file.len(), "{built_in:?} vs {file:?}");
        assert!(!built_in.is_empty());
        for ((name, a), (other, b)) in built_in.iter().zip(file) {
            assert_eq!(name, other);
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(1e-3),
                "{name}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn a_file_without_true_weights_is_an_error_naming_it() {
    let dir = tempdir().unwrap();
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(corridor()).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("true_weights");
    let file = dir.path().join("no-w.json");
    std::fs::write(&file, serde_json::to_vec(&v).unwrap()).unwrap();
    let json = dir.path().join("summary.json");
    let out = ilirl(&[
        "experiment",
        "--env",
        s(&file),
        "--strategies",
        "random,r-cirl",
        "--seeds",
        "2",
        "--summary",
        s(&json),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("no-w.json") && e.contains("true_weights"), "{e}");
    assert!(!json.exists());
    // A file that is not there names itself too.
    let out = ilirl(&["experiment", "--env", "missing/mdp.json", "--seeds", "2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("missing/mdp.json"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_spec_names_mdp_files_relative_to_itself() {
    let dir = tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("specs")).unwrap();
    std::fs::create_dir_all(dir.path().join("mdps")).unwrap();
    std::fs::copy(corridor(), dir.path().join("mdps/corridor.json")).unwrap();
    let spec = dir.path().join("specs/mine.toml");
    std::fs::write(
        &spec,
        "seeds = 3\nstrategies = [\"random\", \"r-cirl\", \"batch\"]\n\
         [axes]\nenv = [\"../mdps/corridor.json\", \"hanoi\"]\noptimizer = [\"sgd\", \"adam\"]\n",
    )
    .unwrap();
    let atlas = dir.path().join("atlas.json");
    let out = ilirl(&["sweep", s(&spec), "--summary", s(&atlas)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&atlas).unwrap()).unwrap();
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    assert_eq!(cells[0]["axes"]["env"], "../mdps/corridor.json");
    assert!(cells[0]["results"]["random"]["final_feature_error_mean"].is_f64());
    // The Markdown's columns are the environments as written; the file has no paper fit.
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("| ../mdps/corridor.json | hanoi |"), "{md}");
    assert!(cells[0]["paper_fit"].is_null());
    assert!(cells[2]["paper_fit"]["published_values"].as_u64().unwrap() > 0);

    // A strategy the file cannot support is refused before any work, naming the file.
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(corridor()).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("true_weights");
    std::fs::write(
        dir.path().join("mdps/corridor.json"),
        serde_json::to_vec(&v).unwrap(),
    )
    .unwrap();
    let out = ilirl(&["sweep", s(&spec)]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(
        e.contains("corridor.json") && e.contains("true_weights"),
        "{e}"
    );
    assert!(!e.contains("training runs in"), "{e}");
}
