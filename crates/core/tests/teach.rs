use ilirl_core::env::{
    Choices, CustomMdp, EnvError, EnvName, Variant, build_custom_task, build_task,
};
use ilirl_core::irl::{Horizon, IrlError, Optimizer, SoftViParams};
use ilirl_core::mdp::{MdpBuilder, MdpError, Trajectory};
use ilirl_core::seed;
use ilirl_core::teach::{
    FeatureEstimate, LearnerStart, Strategy, Task, Teacher, TrainConfig, train,
};
use ndarray::Array3;

use crate::common::random_mdp;

fn config() -> TrainConfig {
    TrainConfig {
        soft_vi: SoftViParams {
            tol: 1e-8,
            ..Default::default()
        }
        .check()
        .unwrap(),
        estimate: FeatureEstimate::Exact,
        rate: Optimizer::InverseT,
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

/// Recorded demonstrations are checked before any work: an empty pool, an empty
/// demonstration, a state or action out of range and an unavailable action are typed errors
/// naming the demonstration and step (not panics later in training).
#[test]
fn recorded_demonstrations_are_checked() {
    // Two states, two actions; action 1 is unavailable in state 1.
    let mdp = MdpBuilder {
        n_states: 2,
        n_actions: 2,
        gamma: 0.9,
        features: Array3::from_shape_fn((2, 2, 2), |(s, a, k)| {
            if (s, a) == (1, 1) {
                0.0
            } else {
                (s + k) as f64
            }
        }),
        transitions: vec![(0, 0, 0, 1.0), (0, 1, 1, 1.0), (1, 0, 0, 1.0)],
        start: vec![1.0, 0.0],
    }
    .build()
    .unwrap();
    let sv = config().soft_vi;
    let demo = |steps: &[(usize, usize)]| Trajectory {
        steps: steps.to_vec(),
    };
    let from = |demos: Vec<Trajectory>| {
        Task::from_demonstrations(mdp.clone(), vec![1.0, -1.0], demos, sv).map(|t| t.n_demos())
    };
    assert_eq!(from(vec![demo(&[(0, 1), (1, 0)]), demo(&[(0, 0)])]), Ok(2));
    assert_eq!(from(Vec::new()), Err(IrlError::NoDemonstrations));
    assert_eq!(
        from(vec![demo(&[(0, 0)]), demo(&[])]),
        Err(IrlError::EmptyDemonstration { index: 1 })
    );
    assert_eq!(
        from(vec![demo(&[(0, 1), (2, 0)])]),
        Err(IrlError::DemonstrationState {
            index: 0,
            step: 1,
            state: 2,
            n_states: 2
        })
    );
    for (bad, action) in [((0, 2), 2), ((1, 1), 1)] {
        let err = from(vec![demo(&[(0, 0)]), demo(&[(0, 1), bad])]).unwrap_err();
        assert_eq!(
            err,
            IrlError::DemonstrationAction {
                index: 1,
                step: 1,
                state: bad.0,
                action,
                n_actions: 2
            }
        );
        assert!(err.to_string().contains("not available"), "{err}");
    }
}

/// A variant's probabilities must lie in [0, 1]: the built-in and custom builders refuse
/// others with the field's name (slip = 1.5 used to panic in `Mdp::with_slip`), and
/// `with_slip` itself returns an error.
#[test]
fn impossible_variants_are_errors() {
    let sv = config().soft_vi;
    for (variant, field, value) in [
        (
            Variant {
                suboptimal: 0.0,
                slip: 1.5,
            },
            "slip",
            1.5,
        ),
        (
            Variant {
                suboptimal: 0.0,
                slip: -0.1,
            },
            "slip",
            -0.1,
        ),
        (
            Variant {
                suboptimal: 1.5,
                slip: 0.0,
            },
            "suboptimal",
            1.5,
        ),
        (
            Variant {
                suboptimal: -0.5,
                slip: 2.0,
            },
            "suboptimal",
            -0.5,
        ),
    ] {
        for err in [
            build_task(EnvName::Grid1, variant, sv, 0).unwrap_err(),
            build_custom_task(
                custom(vec![1.0, -1.0, 0.5]),
                variant,
                &Choices::default(),
                sv,
                0,
            )
            .unwrap_err(),
        ] {
            match err {
                EnvError::Variant { name, value: got } => {
                    assert_eq!((name, got), (field, value), "{variant:?}")
                }
                other => panic!("{variant:?}: {other}"),
            }
        }
    }
    for nan in [
        Variant {
            suboptimal: f64::NAN,
            slip: 0.0,
        },
        Variant {
            suboptimal: 0.0,
            slip: f64::NAN,
        },
    ] {
        assert!(matches!(
            build_task(EnvName::Hanoi, nan, sv, 0),
            Err(EnvError::Variant { .. })
        ));
    }
    // The edges are valid.
    assert!(
        Variant {
            suboptimal: 1.0,
            slip: 1.0
        }
        .check()
        .is_ok()
    );
    let mdp = random_mdp(3, 4, 2, 3, 0.9);
    for slip in [0.0, 1.0] {
        assert!(mdp.with_slip(slip).is_ok());
    }
    for slip in [1.5, -1e-12, f64::NAN] {
        assert!(
            matches!(mdp.with_slip(slip), Err(MdpError::Slip { .. })),
            "{slip}"
        );
    }
}

/// Rescaling ||w*||_1 needs a w* with a finite, non-zero norm: an all-zero w* is an error
/// for a custom MDP (it would divide by zero), and a rescaled w* has the asked norm.
#[test]
fn rescaling_w_star_needs_a_non_zero_norm() {
    let sv = config().soft_vi;
    let choices = Choices {
        w_star_scale: Some(2.0),
        ..Choices::default()
    };
    let t = build_custom_task(
        custom(vec![1.0, -1.0, 0.5]),
        Variant::default(),
        &choices,
        sv,
        0,
    )
    .unwrap();
    let l1: f64 = t.true_weights.iter().map(|x| x.abs()).sum();
    assert!((l1 - 2.0).abs() < 1e-12, "{l1}");
    let err =
        build_custom_task(custom(vec![0.0; 3]), Variant::default(), &choices, sv, 0).unwrap_err();
    assert!(
        matches!(
            err,
            EnvError::WStarRescale {
                scale: 2.0,
                l1: 0.0
            }
        ),
        "{err}"
    );
}

/// A small custom MDP (4 states, 2 actions, 3 features) with w* = `w`, sampled demonstrations.
fn custom(w: Vec<f64>) -> CustomMdp {
    CustomMdp {
        mdp: random_mdp(3, 4, 2, 3, 0.9),
        horizon: Horizon::Finite(5),
        true_weights: w,
        demonstrations: Vec::new(),
    }
}
