use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::{LearningRate, SoftViParams};
use ilirl_core::seed;
use ilirl_core::teach::{FeatureEstimate, LearnerStart, Strategy, Teacher, TrainConfig, train};

fn config() -> TrainConfig {
    TrainConfig {
        soft_vi: SoftViParams {
            tol: 1e-8,
            ..Default::default()
        }
        .check()
        .unwrap(),
        estimate: FeatureEstimate::Exact,
        rate: LearningRate::InverseT,
        learner_start: LearnerStart::Minibatch,
        keep_weights: false,
        ..TrainConfig::default()
    }
}

#[test]
fn curricula_order_by_reward_and_probability() {
    let task = build_task(EnvName::Hanoi, Variant::default(), config().soft_vi, 0).unwrap();
    let mut rng = seed::stream(0, "t", 0);
    let r = Teacher::Reward.order(&task, &mut rng);
    for pair in r.windows(2) {
        assert!(task.demo_reward[pair[0]] >= task.demo_reward[pair[1]]);
    }
    let p = Teacher::Probability.order(&task, &mut rng);
    for pair in p.windows(2) {
        let (a, b) = (task.demo_log_prob[pair[0]], task.demo_log_prob[pair[1]]);
        let tol = ilirl_core::teach::TIE_TOLERANCE * (1.0 + a.abs());
        assert!(a >= b - tol, "{a} before {b}");
        if a == b {
            assert!(pair[0] < pair[1], "exact ties keep pool order");
        }
    }
    let mut anti = Teacher::AntiReward.order(&task, &mut rng);
    anti.reverse();
    assert_eq!(anti, r);
    // The goal's own demonstration has the highest reward.
    assert_eq!(
        task.demos[r[0]].start_state(),
        Some(ilirl_core::mdp::hanoi::goal_state())
    );
    let mut shuffled = Teacher::Random.order(&task, &mut rng);
    assert_ne!(shuffled, (0..81).collect::<Vec<_>>());
    shuffled.sort_unstable();
    assert_eq!(shuffled, (0..81).collect::<Vec<_>>());
}

/// Scores equal up to round-off are ties, given in pool order (reversed by the anticurriculum),
/// whatever the round-off.
#[test]
fn near_equal_scores_are_ties_in_pool_order() {
    let mut task = build_task(EnvName::Hanoi, Variant::default(), config().soft_vi, 0).unwrap();
    let n = task.n_demos();
    for (i, x) in task.demo_log_prob.iter_mut().enumerate() {
        // Three groups of equal scores, each perturbed by alternating round-off.
        let jitter = if i % 2 == 0 { 3e-14 } else { -3e-14 };
        *x = -10.0 * (i % 3) as f64 + jitter * (i as f64);
    }
    let mut rng = seed::stream(0, "t", 0);
    let order = Teacher::Probability.order(&task, &mut rng);
    let expected: Vec<usize> = (0..3)
        .flat_map(|g| (0..n).filter(move |i| i % 3 == g))
        .collect();
    assert_eq!(order, expected);
    let mut anti = Teacher::AntiProbability.order(&task, &mut rng);
    anti.reverse();
    assert_eq!(anti, expected);
    // A real difference is not a tie.
    task.demo_log_prob[3] += 1e-6;
    let order = Teacher::Probability.order(&task, &mut rng);
    assert_eq!(order[0], 3);
}

#[test]
fn every_strategy_uses_each_demonstration_once_and_logs_its_steps() {
    let task = build_task(EnvName::Hanoi, Variant::default(), config().soft_vi, 0).unwrap();
    let w0 = ilirl_core::teach::initial_weights(0, 0, task.mdp.n_features());
    for strategy in [
        "random",
        "r-cirl",
        "anti-p",
        "omniscient",
        "spirl-0.1",
        "batch",
    ] {
        let s = Strategy::parse(strategy).unwrap();
        let h = train(
            &task,
            s,
            w0.clone(),
            &config(),
            &mut seed::stream(0, "o", 0),
            &mut seed::stream(0, "r", 0),
        )
        .unwrap();
        assert_eq!(h.feature_error.len(), h.taken.len() + 1, "{strategy}");
        assert_eq!(h.reward_error.len(), h.feature_error.len());
        if s == Strategy::Batch {
            assert_eq!(h.taken.len(), task.n_demos());
            continue;
        }
        let mut used: Vec<usize> = h.taken.iter().flatten().copied().collect();
        used.sort_unstable();
        assert_eq!(used, (0..task.n_demos()).collect::<Vec<_>>(), "{strategy}");
        if let Strategy::SelfPaced { .. } = s {
            assert_eq!(h.lambda.len(), h.taken.len());
            assert!(
                h.lambda.windows(2).all(|l| l[0] <= l[1]),
                "lambda never shrinks"
            );
        } else {
            assert!(h.taken.iter().all(|b| b.len() == 1));
        }
    }
}

#[test]
fn learning_reduces_the_error_on_every_environment() {
    for env in EnvName::ALL {
        let task = build_task(env, Variant::default(), config().soft_vi, 0).unwrap();
        let w0 = ilirl_core::teach::initial_weights(0, 1, task.mdp.n_features());
        let h = train(
            &task,
            Strategy::Batch,
            w0,
            &config(),
            &mut seed::stream(0, "o", 0),
            &mut seed::stream(0, "r", 0),
        )
        .unwrap();
        let (first, last) = (h.feature_error[0], *h.feature_error.last().unwrap());
        assert!(last < 0.7 * first, "{}: {first} -> {last}", env.name());
    }
}

#[test]
fn suboptimal_and_slip_variants_change_the_demonstrations() {
    let sv = config().soft_vi;
    let clean = build_task(EnvName::Grid3, Variant::default(), sv, 0).unwrap();
    let noisy = build_task(
        EnvName::Grid3,
        Variant {
            suboptimal: 0.3,
            slip: 0.0,
        },
        sv,
        0,
    )
    .unwrap();
    let slip = build_task(
        EnvName::Grid3,
        Variant {
            suboptimal: 0.0,
            slip: 0.2,
        },
        sv,
        0,
    )
    .unwrap();
    let differing = clean
        .demos
        .iter()
        .zip(&noisy.demos)
        .filter(|(a, b)| a != b)
        .count();
    assert!(differing > 50, "{differing} of 100 demonstrations changed");
    // The error target is the optimal policy, not the noisy demonstrations.
    assert_eq!(clean.expert_features, noisy.expert_features);
    assert_ne!(clean.expert_features, slip.expert_features);
}
