use ilirl::io::mdp_json;
use ilirl::irl::Horizon;
use ilirl::mdp::{MdpError, grid, hanoi};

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

#[test]
fn builder_rejects_non_finite_features() {
    let mut b = ilirl::mdp::MdpBuilder {
        n_states: 1,
        n_actions: 1,
        gamma: 0.9,
        features: ndarray::Array3::from_elem((1, 1, 1), 1.0),
        transitions: vec![(0, 0, 0, 1.0)],
        start: vec![1.0],
    };
    b.features[[0, 0, 0]] = f64::NAN;
    assert!(matches!(b.build(), Err(MdpError::FeatureNotFinite { .. })));
}

#[test]
fn paper_environments_have_the_stated_sizes() {
    let g = grid::gridworld().unwrap();
    assert_eq!((g.n_states(), g.n_actions(), g.n_features()), (400, 5, 16));
    assert!(g.state_features().is_some());
    let h = hanoi::hanoi().unwrap();
    assert_eq!((h.n_states(), h.n_actions(), h.n_features()), (81, 6, 81));
    // A 20x20 grid with slip keeps rows stochastic and adds the neighbours' moves.
    let s = g.with_slip(0.2).unwrap();
    let row: Vec<_> = s.transitions(grid::state_of(5, 5), 0).collect();
    assert_eq!(row.len(), 5);
    let up = row
        .iter()
        .find(|(n, _)| *n == grid::state_of(4, 5))
        .unwrap()
        .1;
    assert!((up - (0.8 + 0.2 / 5.0)).abs() < 1e-12);
}
