use ilirl::experiment::summary::summarise;
use ilirl::experiment::{ExperimentParams, run};

fn run_with_threads(threads: usize, params: ExperimentParams) -> String {
    let e = params.check().unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let result = pool.install(|| run(&e, &|| ())).unwrap();
    // Debug formatting of f64 is exact (shortest round-trip), so equal strings mean equal bits.
    format!("{:?}", result.runs) + &serde_json::to_string(&summarise(&result)).unwrap()
}

#[test]
fn same_seed_same_bits_at_any_thread_count() {
    let params = ExperimentParams {
        strategies: vec![
            "random".into(),
            "p-cirl".into(),
            "spirl-0.1".into(),
            "batch".into(),
        ],
        seeds: 6,
        seed: 42,
        slip: 0.2,
        mc_rollouts: Some(5),
        suboptimal: 0.1,
        ..ExperimentParams::new("grid3")
    };
    let one = run_with_threads(1, params.clone());
    let two = run_with_threads(2, params.clone());
    let three = run_with_threads(3, params.clone());
    assert_eq!(one, two);
    assert_eq!(one, three);
    let other = run_with_threads(2, ExperimentParams { seed: 43, ..params });
    assert_ne!(one, other, "the seed matters");
}

/// The hot loops compiled for each vector width this machine has give the same bits: on a
/// deterministic grid, a stochastic one (diagonal transitions), and Hanoi (no diagonals).
#[test]
fn every_vector_width_gives_the_same_bits() {
    use ilirl_core::irl::simd::{Width, available, with_width};
    let cases = [
        ExperimentParams {
            strategies: vec!["p-cirl".into(), "spirl-0.1".into()],
            seeds: 2,
            ..ExperimentParams::new("grid1")
        },
        ExperimentParams {
            strategies: vec!["random".into(), "batch".into()],
            seeds: 2,
            slip: 0.2,
            ..ExperimentParams::new("grid3")
        },
        ExperimentParams {
            strategies: vec!["r-cirl".into()],
            seeds: 2,
            ..ExperimentParams::new("hanoi")
        },
    ];
    let widths = available();
    assert_eq!(widths[0], Width::Portable);
    for params in cases {
        let env = params.env.clone();
        let e = params.check().unwrap();
        // One worker thread, on which the width override applies to every training run.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let at = |w: Width| {
            pool.install(|| with_width(w, || format!("{:?}", run(&e, &|| ()).unwrap().runs)))
        };
        let portable = at(Width::Portable);
        for &w in &widths[1..] {
            assert!(
                at(w) == portable,
                "{} differs from portable on {}",
                w.name(),
                env
            );
        }
    }
}
