use ilirl_core::irl::Horizon;
use ilirl_io::mdp_json;

use crate::common::random_mdp;

#[test]
fn json_round_trip_preserves_the_mdp() {
    let mdp = random_mdp(4, 9, 3, 2, 0.85);
    let doc = mdp_json::to_json(&mdp, Horizon::Finite(5), Some(&[0.5, -0.5]), &[]);
    let text = serde_json::to_string(&doc).unwrap();
    let back = mdp_json::parse(&text).unwrap();
    assert_eq!(back.horizon, Horizon::Finite(5));
    assert_eq!(back.mdp.transition_list(), mdp.transition_list());
    assert_eq!(back.mdp.features(), mdp.features());
    assert_eq!(back.mdp.start(), mdp.start());
    assert_eq!(back.true_weights, Some(vec![0.5, -0.5]));
}

#[test]
fn bad_files_get_one_clear_error() {
    let ok = r#"{"n_states":2,"n_actions":1,"gamma":0.9,"features":[[[1.0]],[[0.0]]],
        "transitions":[[0,0,1,1.0],[1,0,0,1.0]],"start":[1.0,0.0],"horizon":3}"#;
    assert!(mdp_json::parse(ok).is_ok());
    let cases = [
        (ok.replace("0.9", "1.5"), "gamma"),
        (ok.replace("[0,0,1,1.0]", "[0,0,1,0.5]"), "sum to 0.5"),
        (
            ok.replace("[0,0,1,1.0]", "[0,0,7,1.0]"),
            "next state out of range",
        ),
        (
            ok.replace("[[0.0]]]", "[[0.0, 1.0]]]"),
            "features[1][0] has 2 entries",
        ),
        (
            ok.replace("\"start\":[1.0,0.0]", "\"start\":[1.0]"),
            "start distribution has 1 entries",
        ),
        (ok.replace("[0,0,1,1.0]", "[0,0,-1,1.0]"), "invalid value"),
        ("not json".to_string(), "not a valid MDP JSON"),
        (
            ok.replace("[1,0,0,1.0]", "[0,0,0,0.0]"),
            "state 1 has no available action",
        ),
    ];
    for (text, needle) in cases {
        let err = mdp_json::parse(&text).unwrap_err().to_string();
        assert!(err.contains(needle), "expected {needle:?} in {err:?}");
    }
}
