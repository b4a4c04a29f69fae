use ilirl_core::mdp::{MdpError, grid, hanoi};

#[test]
fn builder_rejects_non_finite_features() {
    let mut b = ilirl_core::mdp::MdpBuilder {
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
