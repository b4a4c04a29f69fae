//! MDP files whose declared sizes would allocate terabytes: checked against the file's own
//! length and a memory budget before anything of that size exists, with errors naming the
//! field and the numbers.

use ilirl_io::mdp_json::{self, MdpJsonError, MemoryBudget};

use crate::common::{ilirl, tempdir};

const OK: &str = r#"{"n_states":2,"n_actions":1,"gamma":0.9,"features":[[[1.0]],[[0.0]]],
    "transitions":[[0,0,1,1.0],[1,0,0,1.0]],"start":[1.0,0.0],"horizon":3,
    "true_weights":[1.0]}"#;

#[test]
fn declared_sizes_beyond_the_file_name_the_field() {
    assert!(mdp_json::parse(OK).is_ok());
    for (field, old, value) in [
        ("n_actions", "1", "1000000000000"),
        ("n_actions", "1", "4611686018427387904"),
        ("n_actions", "1", "18446744073709551615"),
        ("n_states", "2", "18446744073709551615"),
    ] {
        let from = format!("\"{field}\":{old},");
        assert!(OK.contains(&from));
        let text = OK.replacen(&from, &format!("\"{field}\":{value},"), 1);
        let err = mdp_json::parse(&text).unwrap_err();
        assert!(
            matches!(&err, MdpJsonError::TooShort { field: f, .. } if *f == field),
            "{field} = {value}: {err}"
        );
        let msg = err.to_string();
        assert!(msg.contains(&format!("{field} = {value}")), "{msg}");
    }
}

#[test]
fn a_feature_dimension_beyond_the_file_names_the_features() {
    // features[0][0] has 10^6 entries, but n_actions = 1000 pairs per state would need 2000 of
    // them: the [S, A, d] table would be 16 GB.
    let zeros = vec!["0"; 1_000_000].join(",");
    let text = format!(
        r#"{{"n_states":2,"n_actions":1000,"gamma":0.9,"features":[[[{zeros}]],[[0]]],
        "transitions":[[0,0,1,1.0],[1,0,0,1.0]],"start":[1.0,0.0],"horizon":3}}"#
    );
    let err = mdp_json::parse(&text).unwrap_err();
    assert!(
        matches!(
            &err,
            MdpJsonError::TooShort {
                value: 1_000_000,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("feature dimension"), "{err}");
}

/// `n` states in a ring, `a` actions; action 0 of state 0 moves to every state.
fn wide_row_mdp(n: usize, a: usize) -> String {
    let features = vec![format!("[{}]", vec!["[0]"; a].join(",")); n].join(",");
    let mut transitions: Vec<String> = (0..n)
        .flat_map(|s| (0..a).map(move |b| (s, b)))
        .filter(|&(s, b)| (s, b) != (0, 0))
        .map(|(s, b)| format!("[{s},{b},{},1]", (s + 1) % n))
        .collect();
    transitions.extend((0..n).map(|t| format!("[0,0,{t},{}]", 1.0 / n as f64)));
    let start: Vec<String> = (0..n)
        .map(|s| if s == 0 { "1" } else { "0" }.to_owned())
        .collect();
    format!(
        r#"{{"n_states":{n},"n_actions":{a},"gamma":0.9,"features":[{features}],
        "transitions":[{}],"start":[{}],"horizon":null,"true_weights":[1]}}"#,
        transitions.join(","),
        start.join(",")
    )
}

#[test]
fn tables_beyond_the_memory_budget_are_refused_before_they_exist() {
    let text = wide_row_mdp(200, 20);
    assert!(mdp_json::parse(&text).is_ok());
    // Padded to the longest row (200), the rows take 200 * 20 * 200 * 16 bytes = 12.8 MB.
    let budget = MemoryBudget { max_bytes: 8 << 20 };
    let err = mdp_json::parse_with_budget(&text, budget).unwrap_err();
    assert!(
        matches!(
            &err,
            MdpJsonError::OverBudget {
                n_states: 200,
                n_actions: 20,
                longest_row: 200,
                ..
            }
        ),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("padded to the longest") && msg.contains("--max-memory"),
        "{msg}"
    );
    // A text whose parse alone would not fit.
    let tiny = MemoryBudget { max_bytes: 1024 };
    let err = mdp_json::parse_with_budget(&text, tiny).unwrap_err();
    assert!(matches!(err, MdpJsonError::TextOverBudget { .. }), "{err}");
}

#[test]
fn the_cli_names_the_file_and_takes_max_memory() {
    let dir = tempdir().unwrap();
    let huge = dir.path().join("huge.json");
    std::fs::write(
        &huge,
        OK.replacen("\"n_actions\":1", "\"n_actions\":1000000000000", 1),
    )
    .unwrap();
    let out = ilirl(&["mdp", "solve", huge.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("huge.json") && stderr.contains("n_actions = 1000000000000"),
        "{stderr}"
    );
    let ok = dir.path().join("ok.json");
    std::fs::write(&ok, OK).unwrap();
    let out = ilirl(&["mdp", "solve", ok.to_str().unwrap(), "--max-memory", "1KiB"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("ok.json") && stderr.contains("--max-memory"),
        "{stderr}"
    );
    let out = ilirl(&[
        "mdp",
        "solve",
        ok.to_str().unwrap(),
        "--max-memory",
        "1.5GiB",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = ilirl(&["mdp", "solve", ok.to_str().unwrap(), "--max-memory", "lots"]);
    assert_eq!(out.status.code(), Some(2));
}
