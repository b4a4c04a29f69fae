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
