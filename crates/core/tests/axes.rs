//! The choices the paper leaves open (the sweep's axes): each default reproduces today's bits,
//! and each other value does what its documentation says.

mod golden;

use ilirl_core::env::{Choices, DemoStarts, EnvError, EnvName, MAX_HORIZON, Variant};
use ilirl_core::env::{build_task, build_task_with, grid_lattice};
use ilirl_core::irl::occupancy::{feature_expectation, mean_features, resolved_steps};
use ilirl_core::irl::{Horizon, IrlError, MaxEntLearner, Optimizer, SoftVi, SoftViParams};
use ilirl_core::mdp::grid::{self, Features, GridMap};
use ilirl_core::seed;
use ilirl_core::teach::{
    DemoPlan, Expert, FeatureEstimate, History, LearnerStart, Normalise, Strategy, Task,
    TeachError, Teacher, TrainConfig, initial_weights, initial_weights_in, train,
};

use crate::common::random_mdp;

fn fnv(h: &mut u64, x: u64) {
    for b in x.to_le_bytes() {
        *h = (*h ^ b as u64).wrapping_mul(0x0000_0100_0000_01B3);
    }
}

fn hash_f(h: &mut u64, xs: &[f64]) {
    fnv(h, xs.len() as u64);
    for x in xs {
        fnv(h, x.to_bits());
    }
}

/// Every bit of a history.
fn hash_history(hi: &History) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325;
    hash_f(&mut h, &hi.feature_error);
    hash_f(&mut h, &hi.reward_error);
    fnv(&mut h, hi.taken.len() as u64);
    for t in &hi.taken {
        fnv(&mut h, t.len() as u64);
        for &i in t {
            fnv(&mut h, i as u64);
        }
    }
    hash_f(&mut h, &hi.lambda);
    fnv(&mut h, hi.weights.len() as u64);
    for w in &hi.weights {
        hash_f(&mut h, w);
    }
    hash_f(&mut h, &hi.final_weights);
    h
}

/// Every bit of a task's demonstrations and the quantities derived from them.
fn hash_task(t: &Task) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325;
    fnv(&mut h, t.horizon as u64);
    hash_f(&mut h, &t.true_weights);
    hash_f(&mut h, t.mdp.start());
    for d in &t.demos {
        fnv(&mut h, d.steps.len() as u64);
        for &(s, a) in &d.steps {
            fnv(&mut h, s as u64);
            fnv(&mut h, a as u64);
        }
    }
    for mu in &t.demo_features {
        hash_f(&mut h, mu);
    }
    hash_f(&mut h, &t.expert_features);
    hash_f(&mut h, &t.demo_log_prob);
    hash_f(&mut h, &t.demo_reward);
    h
}

fn soft_vi() -> SoftVi {
    SoftViParams {
        tol: 1e-7,
        ..Default::default()
    }
    .check()
    .unwrap()
}

fn run(task: &Task, strategy: &str, w0: Vec<f64>, config: &TrainConfig, i: u64) -> History {
    train(
        task,
        Strategy::parse(strategy).unwrap(),
        w0,
        config,
        &mut seed::stream(0, "order", i),
        &mut seed::stream(0, "rollouts", i),
    )
    .unwrap()
}

/// The defaults of every axis give today's tasks and histories, bit for bit: grid1 and Hanoi,
/// optimal and 10 % random demonstrations, exact and Monte-Carlo estimates, both learner
/// starts, every kind of strategy, two seeds (196 hashes from the crate before the axes).
/// A wider comparison against the old crate itself (2592 runs, every environment) was run
/// outside the tree when the axes were added.
#[test]
fn defaults_reproduce_todays_tasks_and_histories_bit_for_bit() {
    let sv = soft_vi();
    let strategies = [
        "random",
        "r-cirl",
        "p-cirl",
        "anti-r",
        "anti-p",
        "omniscient",
        "batch",
        "spirl-0.01",
    ];
    let mut got = Vec::new();
    for env in [EnvName::Grid1, EnvName::Hanoi] {
        let variants = [
            ("clean", Variant::default()),
            (
                "sub10",
                Variant {
                    suboptimal: 0.1,
                    slip: 0.0,
                },
            ),
        ];
        for (vname, variant) in variants {
            let task = build_task(env, variant, sv, 0).unwrap();
            got.push((format!("task {} {vname}", env.name()), hash_task(&task)));
            let estimates = [
                ("exact", FeatureEstimate::Exact),
                ("mc3", FeatureEstimate::MonteCarlo { rollouts: 3 }),
            ];
            for (ename, estimate) in estimates {
                if vname == "sub10" && ename == "mc3" {
                    continue;
                }
                let starts = [
                    ("minibatch", LearnerStart::Minibatch),
                    ("global", LearnerStart::Global),
                ];
                for (lname, learner_start) in starts {
                    let config = TrainConfig {
                        soft_vi: sv,
                        estimate,
                        learner_start,
                        keep_weights: true,
                        ..TrainConfig::default()
                    };
                    for s in strategies {
                        for i in 0..2usize {
                            let w0 = initial_weights(0, i, task.mdp.n_features());
                            let h = run(&task, s, w0, &config, i as u64);
                            got.push((
                                format!("run {} {vname} {ename} {lname} {s} {i}", env.name()),
                                hash_history(&h),
                            ));
                        }
                    }
                }
            }
        }
    }
    assert_eq!(got.len(), golden::GOLDEN.len());
    for ((name, hash), (want_name, want)) in got.iter().zip(golden::GOLDEN) {
        assert_eq!(name, want_name);
        assert_eq!(hash, want, "{name}: {hash:#018x} != today's {want:#018x}");
    }
}

/// The explicit defaults are the implicit ones: `Choices::default()` with the lattice of 100
/// (81 on Hanoi) spelled out, SGD with c = 1, `initial_weights_in` at a = 1.
#[test]
fn spelled_out_defaults_are_the_defaults() {
    let sv = soft_vi();
    assert_eq!(SoftVi::default(), SoftViParams::default().check().unwrap());
    assert_eq!(grid_lattice(10), grid::demo_starts());
    for (env, count) in [(EnvName::Grid1, 100), (EnvName::Hanoi, 81)] {
        let plain = build_task(env, Variant::default(), sv, 3).unwrap();
        let choices = Choices {
            features: Features::Rbf16,
            expert: Expert::Hard,
            w_star_scale: None,
            horizon: None,
            demos: DemoStarts::Lattice { count },
        };
        let spelled = build_task_with(env, Variant::default(), &choices, sv, 3).unwrap();
        assert_eq!(hash_task(&plain), hash_task(&spelled));
        let d = plain.mdp.n_features();
        let w0 = initial_weights(3, 2, d);
        assert_eq!(w0, initial_weights_in(3, 2, d, 1.0).unwrap());
        let base = TrainConfig {
            soft_vi: sv,
            keep_weights: true,
            ..TrainConfig::default()
        };
        let sgd = TrainConfig {
            rate: Optimizer::Sgd { c: 1.0 },
            ..base
        };
        for s in ["random", "omniscient"] {
            let a = run(&plain, s, w0.clone(), &base, 2);
            let b = run(&plain, s, w0.clone(), &sgd, 2);
            assert_eq!(hash_history(&a), hash_history(&b), "{s}");
        }
    }
}

/// One Adam step and one AdaGrad step (and a second of each, where the state matters) against
/// the formulas by hand; `preview` is the step's w_{t+1} to the bit and changes nothing.
#[test]
fn adam_and_adagrad_steps_match_a_hand_computation() {
    let mdp = random_mdp(5, 4, 2, 3, 0.9);
    let w0 = vec![0.5, -0.25, 1.0];
    let g1 = [0.3, -2.0, 0.0];
    let g2 = [-0.1, 0.5, 4.0];
    let sv = soft_vi();

    // Adam, eta = 0.1, beta1 = 0.9, beta2 = 0.999, eps = 1e-8. Step 1: m = 0.1 g, v = 0.001 g^2,
    // m^ = g, v^ = g^2, so the step is eta g / (|g| + eps): +-eta where g != 0, 0 where g = 0.
    let mut adam = MaxEntLearner::new(&mdp, w0.clone(), sv, Optimizer::adam(0.1)).unwrap();
    let preview = adam.preview(&g1);
    assert_eq!(adam.weights(), w0.as_slice(), "preview moves nothing");
    assert_eq!(adam.steps(), 0);
    adam.step_gradient(&g1).unwrap();
    assert_eq!(adam.weights(), preview.as_slice());
    let by_hand1: Vec<f64> = (0..3)
        .map(|k| w0[k] + 0.1 * g1[k] / (g1[k].abs() + 1e-8))
        .collect();
    for k in 0..3 {
        assert!(
            (adam.weights()[k] - by_hand1[k]).abs() < 1e-15,
            "{k}: {} vs {}",
            adam.weights()[k],
            by_hand1[k]
        );
    }
    assert!((adam.weights()[0] - 0.6).abs() < 1e-8);
    assert!((adam.weights()[1] - (-0.35)).abs() < 1e-8);
    assert_eq!(adam.weights()[2], 1.0);
    // Step 2: m = 0.09 g1 + 0.1 g2, v = 0.000999 g1^2 + 0.001 g2^2, bias 1 - 0.81, 1 - 0.998001.
    let preview = adam.preview(&g2);
    adam.step_gradient(&g2).unwrap();
    assert_eq!(adam.weights(), preview.as_slice());
    for k in 0..3 {
        let m = 0.09 * g1[k] + 0.1 * g2[k];
        let v = 0.999 * 0.001 * g1[k] * g1[k] + 0.001 * g2[k] * g2[k];
        let (mh, vh) = (m / (1.0 - 0.81), v / (1.0 - 0.998001));
        let want = by_hand1[k] + 0.1 * mh / (vh.sqrt() + 1e-8);
        assert!((adam.weights()[k] - want).abs() < 1e-14, "{k}");
    }

    // AdaGrad, eta = 0.5, eps = 1e-8: G = g^2, step eta g / (|g| + eps); then G = g1^2 + g2^2.
    let mut ada = MaxEntLearner::new(&mdp, w0.clone(), sv, Optimizer::adagrad(0.5)).unwrap();
    let preview = ada.preview(&g1);
    ada.step_gradient(&g1).unwrap();
    assert_eq!(ada.weights(), preview.as_slice());
    let by_hand1: Vec<f64> = (0..3)
        .map(|k| w0[k] + 0.5 * g1[k] / (g1[k].abs() + 1e-8))
        .collect();
    for k in 0..3 {
        assert!((ada.weights()[k] - by_hand1[k]).abs() < 1e-15, "{k}");
    }
    ada.step_gradient(&g2).unwrap();
    for k in 0..3 {
        let big_g = g1[k] * g1[k] + g2[k] * g2[k];
        let want = by_hand1[k] + 0.5 * g2[k] / (big_g.sqrt() + 1e-8);
        assert!((ada.weights()[k] - want).abs() < 1e-15, "{k}");
    }

    // SGD's preview is w + eta g with eta = c / (t + 1), and the paper's 1/t is c = 1.
    let mut sgd = MaxEntLearner::new(&mdp, w0.clone(), sv, Optimizer::Sgd { c: 2.0 }).unwrap();
    sgd.step_gradient(&g1).unwrap();
    let p = sgd.preview(&g2);
    for k in 0..3 {
        assert_eq!(p[k], sgd.weights()[k] + 1.0 * g2[k]);
    }
}

/// Every optimizer trains (the omniscient teacher through `preview`): the weights move from
/// w0 and the final feature error is below w0's. An impossible value is an error naming the
/// field before any work.
#[test]
fn every_optimizer_trains_and_bad_ones_are_refused() {
    let sv = soft_vi();
    let task = build_task(EnvName::Hanoi, Variant::default(), sv, 0).unwrap();
    let w0 = initial_weights(0, 0, task.mdp.n_features());
    let optimizers = [
        Optimizer::InverseT,
        Optimizer::Sgd { c: 0.5 },
        Optimizer::Constant(0.2),
        Optimizer::adagrad(0.2),
        Optimizer::adam(0.05),
    ];
    for rate in optimizers {
        let config = TrainConfig {
            soft_vi: sv,
            rate,
            ..TrainConfig::default()
        };
        for s in ["random", "omniscient", "spirl-0.1"] {
            let h = run(&task, s, w0.clone(), &config, 0);
            assert!(
                h.feature_error.iter().all(|e| e.is_finite()),
                "{rate:?} {s}"
            );
            assert_ne!(h.final_weights, w0, "{rate:?} {s}: the weights never moved");
            let (first, last) = (
                h.feature_error[0],
                h.feature_error[h.feature_error.len() - 1],
            );
            assert!(
                last < first,
                "{rate:?} {s}: feature error {first} at w0, {last} at the end"
            );
        }
    }
    let config = TrainConfig {
        soft_vi: sv,
        rate: Optimizer::adam(-0.1),
        ..TrainConfig::default()
    };
    let err = train(
        &task,
        Strategy::Batch,
        w0,
        &config,
        &mut seed::stream(0, "o", 0),
        &mut seed::stream(0, "r", 0),
    )
    .unwrap_err();
    assert_eq!(
        err,
        IrlError::Parameter {
            name: "adam eta",
            value: -0.1,
            expected: "a finite number > 0"
        }
    );
}

/// Discount normalisation multiplies both errors and the gradient by exactly 1 - gamma: from
/// w0 = 0 the first step (eta_1 = 1) is the gradient itself, so w_1 is (1 - gamma) times the
/// unnormalised w_1 to the bit, and so are the errors at w0. `error_scale` multiplies the
/// reported errors only: same weights, errors times the scale, to the bit.
#[test]
fn discount_and_error_scale_scale_exactly() {
    let sv = soft_vi();
    for env in [EnvName::Grid1, EnvName::Hanoi] {
        let task = build_task(env, Variant::default(), sv, 0).unwrap();
        let c = 1.0 - task.mdp.gamma();
        let w0 = vec![0.0; task.mdp.n_features()];
        let plain = TrainConfig {
            soft_vi: sv,
            keep_weights: true,
            ..TrainConfig::default()
        };
        let discount = TrainConfig {
            normalise: Normalise::Discount,
            ..plain
        };
        for s in ["r-cirl", "omniscient", "batch"] {
            let a = run(&task, s, w0.clone(), &plain, 0);
            let b = run(&task, s, w0.clone(), &discount, 0);
            assert_eq!(b.feature_error[0], a.feature_error[0] * c, "{s}");
            assert_eq!(b.reward_error[0], a.reward_error[0] * c, "{s}");
            if s != "omniscient" {
                // (The omniscient teacher's choice depends on the step's size.)
                assert_eq!(a.taken[0], b.taken[0]);
                for (x, y) in a.weights[1].iter().zip(&b.weights[1]) {
                    assert_eq!(*y, c * x, "{s}");
                }
            }
            let scaled = TrainConfig {
                error_scale: 2.5,
                ..plain
            };
            let e = run(&task, s, w0.clone(), &scaled, 0);
            assert_eq!(e.weights, a.weights);
            assert_eq!(e.taken, a.taken);
            for (x, y) in a.feature_error.iter().zip(&e.feature_error) {
                assert_eq!(*y, x * 2.5);
            }
            for (x, y) in a.reward_error.iter().zip(&e.reward_error) {
                assert_eq!(*y, x * 2.5);
            }
        }
    }
    let task = build_task(EnvName::Hanoi, Variant::default(), sv, 0).unwrap();
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let config = TrainConfig {
            soft_vi: sv,
            error_scale: bad,
            ..TrainConfig::default()
        };
        let err = train(
            &task,
            Strategy::Batch,
            vec![0.0; task.mdp.n_features()],
            &config,
            &mut seed::stream(0, "o", 0),
            &mut seed::stream(0, "r", 0),
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                IrlError::Parameter {
                    name: "error_scale",
                    ..
                }
            ),
            "{bad}: {err}"
        );
    }
    assert_eq!(Normalise::parse("discount"), Some(Normalise::Discount));
    assert_eq!(Normalise::default(), Normalise::None);
}

/// A soft expert samples from pi_w*: the mean empirical mu of n demonstrations from the same
/// starts converges to pi_w*'s exact mu (the error target) like 1 / sqrt(n): 100, 1000 and
/// 10000 demonstrations (the lattice once, 10 and 100 times), the error shrinking by ~sqrt(10)
/// each time (between 2 and 5, averaged over 4 seeds).
#[test]
fn soft_expert_demonstrations_converge_to_its_feature_expectation() {
    let sv = soft_vi();
    let map = GridMap::OneGoal;
    let lattice = grid::demo_starts();
    let mut mean_err = [0.0; 3];
    for seed_index in 0..4 {
        for (j, repeats) in [1, 10, 100].into_iter().enumerate() {
            let starts: Vec<usize> = (0..repeats).flat_map(|_| lattice.clone()).collect();
            let plan = DemoPlan {
                starts: &starts,
                horizon: grid::HORIZON,
                random_action_prob: 0.0,
                expert: Expert::Soft,
            };
            let mut rng = seed::stream(seed_index, "soft-demos", 0);
            let mdp = grid::gridworld().unwrap();
            let task = Task::sample(mdp, map.true_weights(), plan, sv, &mut rng).unwrap();
            assert_eq!(task.demonstrator, Expert::Soft);
            let mu = mean_features(&task.mdp, &task.demos);
            let err: f64 = mu
                .iter()
                .zip(&task.expert_features)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            mean_err[j] += err / 4.0;
        }
    }
    for j in 0..2 {
        let ratio = mean_err[j] / mean_err[j + 1];
        assert!((2.0..5.0).contains(&ratio), "errors {mean_err:?}");
    }
}

/// The soft expert through the environment: its own stream, its target is pi_w*'s mu (not the
/// hard expert's), and a learner at w* has zero expected error only against it.
#[test]
fn soft_expert_task_targets_the_soft_policy() {
    let sv = soft_vi();
    let soft = Choices {
        expert: Expert::Soft,
        ..Choices::default()
    };
    let hard = build_task(EnvName::Grid1, Variant::default(), sv, 0).unwrap();
    let a = build_task_with(EnvName::Grid1, Variant::default(), &soft, sv, 0).unwrap();
    let b = build_task_with(EnvName::Grid1, Variant::default(), &soft, sv, 0).unwrap();
    let c = build_task_with(EnvName::Grid1, Variant::default(), &soft, sv, 1).unwrap();
    assert_eq!(hash_task(&a), hash_task(&b), "reproducible");
    assert_ne!(hash_task(&a), hash_task(&c), "the seed draws them");
    assert_ne!(a.demos, hard.demos);
    assert_eq!(a.expert.action, hard.expert.action);
    assert_eq!(hard.demonstrator, Expert::Hard);
    let mut solver = ilirl_core::irl::SoftSolver::new(&a.mdp, sv);
    solver.solve_weights(&a.true_weights).unwrap();
    let mu = feature_expectation(
        &a.mdp,
        solver.policy(),
        a.mdp.start(),
        Horizon::Finite(a.horizon),
    );
    for (x, y) in mu.iter().zip(&a.expert_features) {
        assert!((x - y).abs() < 1e-6, "{x} vs {y}");
    }
    assert_ne!(a.expert_features, hard.expert_features);
}

/// The gridworld features: their sizes, and the reward each cell gets from each map's w*
/// (onehot: rbf16's reward of the cell; blocks16: the block's value).
#[test]
fn grid_features_have_their_dimensions_and_rewards() {
    let sv = soft_vi();
    assert_eq!(Features::default(), Features::Rbf16);
    for (f, d) in [
        (Features::Rbf16, 16),
        (Features::OneHot, 400),
        (Features::Blocks16, 16),
    ] {
        assert_eq!(f.dim(), d);
        assert_eq!(Features::parse(f.name()), Some(f));
        let mdp = grid::gridworld_with(f).unwrap();
        assert_eq!(mdp.n_features(), d);
        let phi = mdp.state_features().unwrap();
        for s in 0..400 {
            assert!((phi.row(s).sum() - 1.0).abs() < 1e-12, "rows sum to 1");
        }
    }
    let onehot = grid::gridworld_with(Features::OneHot).unwrap();
    let blocks = grid::gridworld_with(Features::Blocks16).unwrap();
    let rbf = grid::gridworld().unwrap();
    let n_a = grid::N_ACTIONS;
    for map in GridMap::ALL {
        let w = map.true_weights();
        assert_eq!(map.true_weights_in(Features::Rbf16), w);
        assert_eq!(map.true_weights_in(Features::Blocks16), w);
        let rbf_map = grid::reward_map(&w);
        let r_one = onehot.reward(&map.true_weights_in(Features::OneHot));
        let r_blk = blocks.reward(&w);
        let r_rbf = rbf.reward(&w);
        for s in 0..400 {
            let (row, col) = grid::cell_of(s);
            let block = (row / 5) * 4 + col / 5;
            assert_eq!(grid::block_of(s), block);
            for a in 0..n_a {
                assert_eq!(r_one[s * n_a + a], rbf_map[[row, col]]);
                assert!((r_one[s * n_a + a] - r_rbf[s * n_a + a]).abs() < 1e-15);
                assert_eq!(r_blk[s * n_a + a], w[block]);
            }
        }
        assert_eq!(grid::reward_map_in(Features::Blocks16, &w)[[19, 19]], w[15]);
    }
    // The onehot task is rbf16's reward in another basis: the same hard expert.
    let choices = Choices {
        features: Features::OneHot,
        ..Choices::default()
    };
    let one = build_task_with(EnvName::Grid1, Variant::default(), &choices, sv, 0).unwrap();
    let base = build_task(EnvName::Grid1, Variant::default(), sv, 0).unwrap();
    assert_eq!(one.mdp.n_features(), 400);
    assert_eq!(one.expert.action, base.expert.action);
    assert_eq!(one.demos, base.demos);
    // Hanoi has only its own features.
    let err = build_task_with(EnvName::Hanoi, Variant::default(), &choices, sv, 0).unwrap_err();
    assert!(matches!(
        err,
        EnvError::Features {
            env: "hanoi",
            features: "onehot"
        }
    ));
}

/// ||w*||_1, w0's range, the horizon and the demonstrations' starts do what they say, and
/// impossible values are typed errors naming the field and value.
#[test]
fn scale_range_horizon_and_starts_choices() {
    let sv = soft_vi();
    let v = Variant::default();
    let build = |env, choices: Choices| build_task_with(env, v, &choices, sv, 0);

    // w_star_scale
    for env in [EnvName::Grid3, EnvName::Hanoi] {
        let t = build(
            env,
            Choices {
                w_star_scale: Some(3.0),
                ..Choices::default()
            },
        )
        .unwrap();
        let l1: f64 = t.true_weights.iter().map(|x| x.abs()).sum();
        assert!((l1 - 3.0).abs() < 1e-12);
    }
    let t = build(
        EnvName::Grid1,
        Choices {
            features: Features::OneHot,
            w_star_scale: Some(1.0),
            ..Choices::default()
        },
    )
    .unwrap();
    let l1: f64 = t.true_weights.iter().map(|x| x.abs()).sum();
    assert!((l1 - 1.0).abs() < 1e-12);
    for bad in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        let err = build(
            EnvName::Grid1,
            Choices {
                w_star_scale: Some(bad),
                ..Choices::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, EnvError::WStarScale { .. }), "{bad}: {err}");
    }

    // w0_range
    let w = initial_weights_in(0, 0, 1000, 0.1).unwrap();
    assert!(w.iter().all(|x| x.abs() <= 0.1));
    assert!(w.iter().any(|x| x.abs() > 0.09));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::MAX] {
        assert!(matches!(
            initial_weights_in(0, 0, 3, bad),
            Err(TeachError::W0Range { .. })
        ));
    }

    // horizon
    let t = build(
        EnvName::Hanoi,
        Choices {
            horizon: Some(Horizon::Finite(7)),
            ..Choices::default()
        },
    )
    .unwrap();
    assert_eq!(t.horizon, 7);
    assert!(t.demos.iter().all(|d| d.len() == 7));
    let t = build(
        EnvName::Grid1,
        Choices {
            horizon: Some(Horizon::Infinite),
            ..Choices::default()
        },
    )
    .unwrap();
    assert_eq!(t.horizon, resolved_steps(grid::GAMMA));
    let table = t.expert.to_table(t.mdp.n_actions());
    let mu_inf = feature_expectation(&t.mdp, &table, t.mdp.start(), Horizon::Infinite);
    for (x, y) in mu_inf.iter().zip(&t.expert_features) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
    for bad in [0, MAX_HORIZON + 1] {
        let err = build(
            EnvName::Grid1,
            Choices {
                horizon: Some(Horizon::Finite(bad)),
                ..Choices::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, EnvError::Horizon { value } if value == bad));
    }

    // demos: a 4x4 lattice at the blocks' centres, random distinct starts
    let t = build(
        EnvName::Grid2,
        Choices {
            demos: DemoStarts::Lattice { count: 16 },
            ..Choices::default()
        },
    )
    .unwrap();
    let starts: Vec<usize> = t.demos.iter().map(|d| d.start_state().unwrap()).collect();
    let want: Vec<usize> = [2, 7, 12, 17]
        .iter()
        .flat_map(|&r| [2, 7, 12, 17].map(|c| grid::state_of(r, c)))
        .collect();
    assert_eq!(starts, want);
    for &s in &want {
        assert_eq!(t.mdp.start()[s], 1.0 / 16.0);
    }
    assert_eq!(t.mdp.start().iter().filter(|&&p| p > 0.0).count(), 16);
    for (env, count) in [(EnvName::Grid1, 30), (EnvName::Hanoi, 20)] {
        let choices = Choices {
            demos: DemoStarts::Random { count },
            ..Choices::default()
        };
        let a = build_task_with(env, v, &choices, sv, 4).unwrap();
        let b = build_task_with(env, v, &choices, sv, 4).unwrap();
        let c = build_task_with(env, v, &choices, sv, 5).unwrap();
        let starts =
            |t: &Task| -> Vec<usize> { t.demos.iter().map(|d| d.start_state().unwrap()).collect() };
        assert_eq!(starts(&a), starts(&b));
        assert_ne!(starts(&a), starts(&c));
        assert_eq!(a.n_demos(), count);
        assert!(
            starts(&a).windows(2).all(|p| p[0] < p[1]),
            "distinct, in order"
        );
        for s in starts(&a) {
            assert_eq!(a.mdp.start()[s], 1.0 / count as f64);
        }
        // The teachers and the learner work on the smaller pool.
        let w0 = initial_weights(0, 0, a.mdp.n_features());
        let h = run(&a, "p-cirl", w0, &TrainConfig::default(), 0);
        assert_eq!(h.feature_error.len(), count + 1);
        assert_eq!(
            Teacher::Random
                .order(&a, &mut seed::stream(0, "o", 0))
                .len(),
            count
        );
    }
    let bad = [
        (EnvName::Grid1, DemoStarts::Lattice { count: 0 }),
        (EnvName::Grid1, DemoStarts::Lattice { count: 50 }),
        (EnvName::Grid1, DemoStarts::Lattice { count: 441 }),
        (EnvName::Grid1, DemoStarts::Random { count: 0 }),
        (EnvName::Grid1, DemoStarts::Random { count: 401 }),
        (EnvName::Hanoi, DemoStarts::Lattice { count: 80 }),
        (EnvName::Hanoi, DemoStarts::Random { count: 82 }),
    ];
    for (env, demos) in bad {
        let err = build(
            env,
            Choices {
                demos,
                ..Choices::default()
            },
        )
        .unwrap_err();
        assert!(matches!(err, EnvError::Demos { .. }), "{demos:?}: {err}");
    }
}
