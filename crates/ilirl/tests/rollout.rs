//! The joint-space LQR in the ideal model (stability, a known answer, degenerate covariances)
//! and the MDP rolled out in the simulator (moves, errors, self-loops, along a demonstration).

use ilirl_core::seed;
use ilirl_robot::control::lqr::{Component, JointLqr, LqrParams, StateMatrix, double_integrator};
use ilirl_robot::control::plan::DemoParams;
use ilirl_robot::episode::Phase;
use ilirl_robot::{self as robot, DOF, Q_TYPICAL};
use ilirl_sim::demo::record_session;
use ilirl_sim::rollout::{Rollout, RolloutParams, rollout};
use ilirl_sim::{SceneParams, SimError};
use rand::Rng;

const PERIOD_SECS: f64 = 4.0 / 240.0;

fn diag(variance: f64) -> [[f64; DOF]; DOF] {
    let mut c = [[0.0; DOF]; DOF];
    for (j, row) in c.iter_mut().enumerate() {
        row[j] = variance;
    }
    c
}

/// A random SPD covariance with eigenvalues spread over about four decades (rad^2).
fn random_covariance(rng: &mut seed::Rng) -> [[f64; DOF]; DOF] {
    let mut l = [[0.0; DOF]; DOF];
    for row in l.iter_mut() {
        for v in row.iter_mut() {
            *v = rng.gen_range(-0.1..=0.1);
        }
    }
    let mut c = [[0.0; DOF]; DOF];
    for i in 0..DOF {
        for j in 0..DOF {
            c[i][j] = (0..DOF).map(|k| l[i][k] * l[j][k]).sum::<f64>();
        }
        c[i][i] += 1e-5;
    }
    c
}

fn spectral_radius(m: &StateMatrix) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Runs the ideal double integrator under the gain (optionally with the acceleration
/// scaled to a cap) for `secs`; returns the final position error and speed (max-abs).
fn ideal_run(lqr: &JointLqr, mean: &[f64; DOF], q0: [f64; DOF], cap: f64, secs: f64) -> (f64, f64) {
    let t = lqr.period_secs();
    let (mut q, mut v) = (q0, [0.0; DOF]);
    for _ in 0..(secs / t).round() as usize {
        let mut u = lqr.acceleration(&q, &v);
        let peak = u.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if peak > cap {
            u.iter_mut().for_each(|x| *x *= cap / peak);
        }
        for j in 0..DOF {
            q[j] += v[j] * t + 0.5 * u[j] * t * t;
            v[j] += u[j] * t;
        }
    }
    let err = (0..DOF).map(|j| (q[j] - mean[j]).abs()).fold(0.0, f64::max);
    let speed = v.iter().map(|x| x.abs()).fold(0.0, f64::max);
    (err, speed)
}

#[test]
fn lqr_closed_loop_is_stable_and_converges_in_the_ideal_model() {
    let mut rng = seed::stream(3, "test-lqr", 0);
    for _ in 0..5 {
        let c = Component {
            mean: Q_TYPICAL,
            covariance: random_covariance(&mut rng),
        };
        let lqr = JointLqr::new(&c, &LqrParams::default(), PERIOD_SECS).unwrap();
        let rho = spectral_radius(&lqr.closed_loop());
        assert!(rho < 1.0, "spectral radius {rho}");
        // Every direction's weight lies between the floor and the stiffest.
        let w = lqr.position_weights();
        assert!(w[0] >= 1.5_f64.powi(4) * (1.0 - 1e-9), "{w:?}");
        assert!(
            (w[DOF - 1] - 4.0_f64.powi(4)).abs() < 1e-9 * w[DOF - 1],
            "{w:?}"
        );
        let mut q0 = Q_TYPICAL;
        for q in q0.iter_mut() {
            *q += rng.gen_range(-0.5..=0.5);
        }
        // Unsaturated: 10 s is about 10 time constants of the softest direction.
        let (err, speed) = ideal_run(&lqr, &c.mean, q0, f64::INFINITY, 10.0);
        assert!(
            err < 1e-3 && speed < 1e-3,
            "error {err} rad, speed {speed} rad/s"
        );
        // With the acceleration capped at 2 rad/s^2 it still gets there.
        let (err, speed) = ideal_run(&lqr, &c.mean, q0, 2.0, 15.0);
        assert!(
            err < 1e-3 && speed < 1e-3,
            "capped: error {err} rad, speed {speed} rad/s"
        );
    }
}

/// Known answer: with an isotropic covariance the problem splits into 7 identical scalar
/// double integrators; their 2x2 Riccati equation, iterated independently here, gives the
/// same gains.
#[test]
fn isotropic_target_gives_the_scalar_double_integrator_gain() {
    let params = LqrParams::default();
    let c = Component {
        mean: [0.0; DOF],
        covariance: diag(0.02 * 0.02),
    };
    let lqr = JointLqr::new(&c, &params, PERIOD_SECS).unwrap();
    let t = PERIOD_SECS;
    let (qp, qv) = (
        params.max_natural_freq_rad_s.powi(4),
        params.velocity_weight,
    );
    // p = [[p11, p12], [p12, p22]]; a = [[1, t], [0, 1]]; b = [t^2/2, t].
    let (b1, b2) = (0.5 * t * t, t);
    let (mut p11, mut p12, mut p22) = (qp, 0.0, qv);
    let mut k = (0.0, 0.0);
    for _ in 0..200_000 {
        // b'p, then s = 1 + b'pb, k = b'pa / s.
        let (bp1, bp2) = (b1 * p11 + b2 * p12, b1 * p12 + b2 * p22);
        let s = 1.0 + bp1 * b1 + bp2 * b2;
        k = (bp1 / s, (bp1 * t + bp2) / s);
        // p' = q + a' p (a - b k).
        let (m11, m12, m21, m22) = (1.0 - b1 * k.0, t - b1 * k.1, -b2 * k.0, 1.0 - b2 * k.1);
        let (ap11, ap12, ap21, ap22) = (p11, p12, t * p11 + p12, t * p12 + p22);
        let n11 = qp + ap11 * m11 + ap12 * m21;
        let n12 = ap11 * m12 + ap12 * m22;
        let n22 = qv + ap21 * m12 + ap22 * m22;
        (p11, p12, p22) = (n11, n12, n22);
    }
    let g = lqr.gain();
    for j in 0..DOF {
        for i in 0..2 * DOF {
            let expected = if i == j {
                k.0
            } else if i == DOF + j {
                k.1
            } else {
                0.0
            };
            assert!(
                (g[(j, i)] - expected).abs() < 1e-6 * k.0,
                "K[{j},{i}] = {}, expected {expected}",
                g[(j, i)]
            );
        }
    }
    // The continuous-time values are close at 60 Hz: k_p = w^2 = 16, k_d = sqrt(qv + 2 w^2).
    assert!(
        (k.0 - 16.0).abs() < 1.5 && (k.1 - 33.0_f64.sqrt()).abs() < 0.5,
        "{k:?}"
    );
    let (a, b) = double_integrator(t);
    assert_eq!((a[(0, DOF)], b[(0, 0)], b[(DOF, 0)]), (t, 0.5 * t * t, t));
}

#[test]
fn degenerate_covariance_is_regularised() {
    // Rank 1 (all the spread along one direction) and rank 0.
    let u = [0.3, -0.2, 0.1, 0.4, 0.0, -0.1, 0.2];
    let mut rank1 = [[0.0; DOF]; DOF];
    for i in 0..DOF {
        for j in 0..DOF {
            rank1[i][j] = u[i] * u[j];
        }
    }
    for covariance in [rank1, [[0.0; DOF]; DOF]] {
        let c = Component {
            mean: Q_TYPICAL,
            covariance,
        };
        let lqr = JointLqr::new(&c, &LqrParams::default(), PERIOD_SECS).unwrap();
        assert!(lqr.gain().iter().all(|v| v.is_finite()));
        assert!(spectral_radius(&lqr.closed_loop()) < 1.0);
        let mut q = Q_TYPICAL;
        q[1] += 0.1;
        let d = lqr.mahalanobis(&q);
        assert!(d.is_finite() && d > 0.0, "{d}");
        let (err, _) = ideal_run(&lqr, &c.mean, q, 2.0, 15.0);
        assert!(err < 1e-3, "{err}");
    }
    // And in the simulator: one short move to a degenerate target, no NaN anywhere.
    let mut mean = Q_TYPICAL;
    mean[0] += 0.1;
    let components = [
        Component {
            mean: Q_TYPICAL,
            covariance: diag(1e-4),
        },
        Component {
            mean,
            covariance: rank1,
        },
    ];
    let params = RolloutParams {
        max_moves: 1,
        max_secs_per_move: 1.0,
        settle_secs: 0.0,
        ..RolloutParams::default()
    };
    let r = rollout(
        &SceneParams::default(),
        &components,
        &nearest(&components),
        &mut |_| 1,
        1,
        Q_TYPICAL,
        &params,
    )
    .unwrap();
    assert_eq!(r.moves, 1);
    assert!(
        r.samples
            .iter()
            .all(|s| s.q_rad.iter().all(|v| v.is_finite()))
    );
}

/// `assign` by the nearest mean (Euclidean in joint space).
fn nearest(components: &[Component]) -> impl Fn(&[f64; DOF]) -> usize + Sync + use<> {
    let means: Vec<[f64; DOF]> = components.iter().map(|c| c.mean).collect();
    move |q| {
        let d = |m: &[f64; DOF]| (0..DOF).map(|j| (q[j] - m[j]).powi(2)).sum::<f64>();
        (0..means.len())
            .min_by(|&a, &b| d(&means[a]).total_cmp(&d(&means[b])))
            .unwrap_or(0)
    }
}

#[test]
fn moves_the_simulated_arm_to_a_nearby_state() {
    let offset = [0.15, -0.1, 0.1, 0.15, -0.1, 0.1, 0.2];
    let mut mean = Q_TYPICAL;
    for (m, o) in mean.iter_mut().zip(offset) {
        *m += o;
    }
    let components = [
        Component {
            mean: Q_TYPICAL,
            covariance: diag(0.01 * 0.01),
        },
        Component {
            mean,
            covariance: diag(0.01 * 0.01),
        },
    ];
    let scene = SceneParams::default();
    let params = RolloutParams::default();
    let start = std::time::Instant::now();
    let r = rollout(
        &scene,
        &components,
        &nearest(&components),
        &mut |_| 1,
        1,
        Q_TYPICAL,
        &params,
    )
    .unwrap();
    println!(
        "{:?} moves {} timed out {} tilt {:.2} in cup {} dropped {} secs {:.2} wall {:?}",
        r.states,
        r.moves,
        r.timed_out_moves,
        r.max_transit_tilt_deg,
        r.ball_in_cup,
        r.ball_dropped,
        r.duration_secs,
        start.elapsed()
    );
    assert!(r.reached_goal, "{r:?}");
    assert_eq!(r.states, [0, 1]);
    assert_eq!((r.moves, r.timed_out_moves), (1, 0));
    assert!(r.within_limits);
    let chain = robot::panda_chain().unwrap();
    for s in &r.samples {
        chain.check_limits(&s.q_rad).unwrap();
    }
    let last = r.samples.last().unwrap();
    let err = (0..DOF)
        .map(|j| (last.q_rad[j] - mean[j]).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.02, "final error {err} rad");
    assert_eq!(r.samples.first().map(|s| s.phase), Some(Phase::Settle));
    assert_eq!(last.phase, Phase::Hold);
    // Same inputs, same bits.
    let again = rollout(
        &scene,
        &components,
        &nearest(&components),
        &mut |_| 1,
        1,
        Q_TYPICAL,
        &params,
    )
    .unwrap();
    assert!(again == r);
}

#[test]
fn bad_inputs_get_clear_errors() {
    let scene = SceneParams::default();
    let params = RolloutParams {
        settle_secs: 0.0,
        ..RolloutParams::default()
    };
    let one = [Component {
        mean: Q_TYPICAL,
        covariance: diag(1e-4),
    }];
    let mut other = Q_TYPICAL;
    other[0] += 0.2;
    let two = [
        one[0].clone(),
        Component {
            mean: other,
            covariance: diag(1e-4),
        },
    ];
    let run = |components: &[Component],
               assign: &(dyn Fn(&[f64; DOF]) -> usize + Sync),
               policy: &mut dyn FnMut(usize) -> usize,
               goal: usize,
               params: &RolloutParams|
     -> Result<Rollout, SimError> {
        rollout(&scene, components, assign, policy, goal, Q_TYPICAL, params)
    };
    let e = run(&[], &|_| 0, &mut |_| 0, 0, &params).unwrap_err();
    assert!(matches!(e, SimError::NoComponents), "{e}");
    assert!(e.to_string().contains("at least one"), "{e}");

    let e = run(&two, &|_| 0, &mut |_| 1, 2, &params).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::StateOutOfRange {
                what: "goal",
                index: 2,
                count: 2
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("goal 2 is not a state"), "{e}");

    let e = run(&two, &nearest(&two), &mut |_| 7, 1, &params).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::StateOutOfRange {
                index: 7,
                count: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("policy's next state 7"), "{e}");

    let e = run(&two, &|_| 5, &mut |_| 1, 1, &params).unwrap_err();
    assert!(e.to_string().contains("assign's state 5"), "{e}");

    let mut nan = two.clone();
    nan[1].covariance[2][3] = f64::NAN;
    let e = run(&nan, &nearest(&two), &mut |_| 1, 1, &params).unwrap_err();
    assert!(
        matches!(
            e,
            SimError::ComponentNotFinite {
                index: 1,
                field: "covariance"
            }
        ),
        "{e}"
    );

    for (bad, name) in [
        (
            RolloutParams {
                max_moves: 0,
                ..params.clone()
            },
            "max_moves",
        ),
        (
            RolloutParams {
                arrive_mahalanobis: f64::NAN,
                ..params.clone()
            },
            "arrive_mahalanobis",
        ),
        (
            RolloutParams {
                lqr: LqrParams {
                    min_natural_freq_rad_s: 9.0,
                    ..LqrParams::default()
                },
                ..params.clone()
            },
            "min_natural_freq_rad_s",
        ),
    ] {
        let e = run(&two, &nearest(&two), &mut |_| 1, 1, &bad).unwrap_err();
        assert!(e.to_string().contains(name), "{e}");
    }
    let mut outside = Q_TYPICAL;
    outside[3] = 0.5;
    let e = rollout(
        &scene,
        &two,
        &nearest(&two),
        &mut |_| 1,
        1,
        outside,
        &params,
    )
    .unwrap_err();
    assert!(e.to_string().contains("panda_joint4"), "{e}");
}

#[test]
fn self_loops_hold_and_the_move_budget_ends_the_rollout() {
    let mut other = Q_TYPICAL;
    other[0] += 0.2;
    let components = [
        Component {
            mean: Q_TYPICAL,
            covariance: diag(1e-4),
        },
        Component {
            mean: other,
            covariance: diag(1e-4),
        },
    ];
    let params = RolloutParams {
        max_moves: 3,
        settle_secs: 0.0,
        ..RolloutParams::default()
    };
    let r = rollout(
        &SceneParams::default(),
        &components,
        &nearest(&components),
        &mut |s| s,
        1,
        Q_TYPICAL,
        &params,
    )
    .unwrap();
    assert_eq!(r.states, [0, 0, 0, 0]);
    assert_eq!(r.moves, 3);
    assert!(
        !r.reached_goal && !r.ball_dropped && !r.ball_in_cup,
        "{r:?}"
    );
    // Three half-second holds.
    assert!((r.duration_secs - 1.5).abs() < 0.01, "{}", r.duration_secs);
}

/// End to end: two scripted demonstrations give real joint paths; five states along each
/// (the start, a third and two thirds of the way through the level transit, its end above
/// the cup, and the tipped pose at the end as the goal) with a "next state" policy.
#[test]
fn rolling_out_along_a_demonstration_delivers_the_ball() {
    let scene = SceneParams::default();
    let demos = DemoParams {
        demos: 2,
        explorations: 0,
        ..DemoParams::default()
    };
    let session = record_session(&scene, &demos, 1).unwrap();
    let params = RolloutParams::default();
    for e in session.demonstrations() {
        let s = &e.samples;
        let first = |p: Phase| s.iter().position(|x| x.phase == p).unwrap();
        let (transit, tip) = (first(Phase::Transit), first(Phase::Tip));
        let along = [
            0,
            transit + (tip - transit) / 3,
            transit + 2 * (tip - transit) / 3,
            tip - 1,
            s.len() - 1,
        ];
        let components: Vec<Component> = along
            .iter()
            .map(|&i| Component {
                mean: s[i].q_rad,
                covariance: diag(0.02 * 0.02),
            })
            .collect();
        let goal = components.len() - 1;
        let r = rollout(
            &scene,
            &components,
            &nearest(&components),
            &mut |c| (c + 1).min(goal),
            goal,
            s[0].q_rad,
            &params,
        )
        .unwrap();
        assert_eq!(r.states, [0, 1, 2, 3, 4], "demo {}: {r:?}", e.id);
        assert!(r.reached_goal && r.within_limits, "demo {}", e.id);
        assert_eq!(r.timed_out_moves, 0, "demo {}", e.id);
        assert!(
            r.max_transit_tilt_deg < 10.0,
            "demo {}: {}",
            e.id,
            r.max_transit_tilt_deg
        );
        assert!(
            r.ball_in_cup && !r.ball_dropped,
            "demo {}: ball at {:?}",
            e.id,
            r.samples.last().map(|x| x.ball.translation.vector)
        );
    }
}
