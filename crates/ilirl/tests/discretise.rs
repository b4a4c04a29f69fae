//! discretise/: Gaussian overlaps against independent formulas, recovery of a known 5-blob
//! path, determinism, error values, degenerate data, and an ignored 40-component timing run.

use ilirl_core::seed;
use ilirl_robot::discretise::{
    DIM, Discretisation, DiscretiseError, DiscretiseParams, Episode, GoalChoice,
    MAX_REG_ESCALATIONS, Mat7, RestartOutcome, discretise, discretise_observed,
    log_gaussian_overlap,
};
use rand::Rng;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Standard normal by Box-Muller (rand 0.8 has no Normal without rand_distr).
fn normal(rng: &mut seed::Rng) -> f64 {
    let u1: f64 = 1.0 - rng.r#gen::<f64>(); // (0, 1]: ln is finite
    let u2: f64 = rng.r#gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn diag(v: [f64; DIM]) -> Mat7 {
    let mut m = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        m[i][i] = v[i];
    }
    m
}

/// ln N(x; m, v) in 1-D.
fn log_normal_1d(x: f64, m: f64, v: f64) -> f64 {
    -0.5 * (LN_2PI + v.ln() + (x - m) * (x - m) / v)
}

fn matmul(a: &Mat7, b: &Mat7) -> Mat7 {
    let mut c = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            c[i][j] = (0..DIM).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn transpose(a: &Mat7) -> Mat7 {
    let mut t = [[0.0; DIM]; DIM];
    for i in 0..DIM {
        for j in 0..DIM {
            t[i][j] = a[j][i];
        }
    }
    t
}

/// A rotation of R^7 as a product of Givens rotations with random angles.
fn random_rotation(rng: &mut seed::Rng) -> Mat7 {
    let mut r = diag([1.0; DIM]);
    for i in 0..DIM {
        for j in (i + 1)..DIM {
            let t: f64 = rng.r#gen::<f64>() * std::f64::consts::TAU;
            let mut g = diag([1.0; DIM]);
            g[i][i] = t.cos();
            g[j][j] = t.cos();
            g[i][j] = -t.sin();
            g[j][i] = t.sin();
            r = matmul(&g, &r);
        }
    }
    r
}

fn rotate_vec(r: &Mat7, v: &[f64; DIM]) -> [f64; DIM] {
    std::array::from_fn(|i| (0..DIM).map(|k| r[i][k] * v[k]).sum())
}

#[test]
fn overlap_matches_product_of_1d_overlaps_and_is_rotation_invariant_and_symmetric() {
    let mut rng = seed::stream(1, "test-overlap", 0);
    for _ in 0..50 {
        let ma: [f64; DIM] = std::array::from_fn(|_| normal(&mut rng));
        let mb: [f64; DIM] = std::array::from_fn(|_| normal(&mut rng));
        let va: [f64; DIM] = std::array::from_fn(|_| 0.01 + rng.r#gen::<f64>());
        let vb: [f64; DIM] = std::array::from_fn(|_| 0.01 + rng.r#gen::<f64>());
        // Diagonal covariances: the 7-D integral factorises into 1-D overlaps.
        let direct: f64 = (0..DIM)
            .map(|i| log_normal_1d(ma[i], mb[i], va[i] + vb[i]))
            .sum();
        let got = log_gaussian_overlap(&ma, &diag(va), &mb, &diag(vb)).unwrap();
        assert!((got - direct).abs() < 1e-10, "{got} vs {direct}");

        // Rotating both Gaussians by the same R leaves the integral unchanged: checks the
        // full-covariance path against the separable formula.
        let r = random_rotation(&mut rng);
        let rt = transpose(&r);
        let ca = matmul(&matmul(&r, &diag(va)), &rt);
        let cb = matmul(&matmul(&r, &diag(vb)), &rt);
        let (ra, rb) = (rotate_vec(&r, &ma), rotate_vec(&r, &mb));
        let full = log_gaussian_overlap(&ra, &ca, &rb, &cb).unwrap();
        assert!((full - direct).abs() < 1e-9, "{full} vs {direct}");
        let swapped = log_gaussian_overlap(&rb, &cb, &ra, &ca).unwrap();
        assert_eq!(full.to_bits(), swapped.to_bits());
    }
    // Far apart components: the overlap is below f64's range but its log is fine.
    let far = log_gaussian_overlap(
        &[0.0; DIM],
        &diag([1e-4; DIM]),
        &[1.0; DIM],
        &diag([1e-4; DIM]),
    )
    .unwrap();
    assert!(far.is_finite() && far < -10_000.0, "{far}");
    // S_a + S_b not positive definite.
    let err = log_gaussian_overlap(
        &[0.0; DIM],
        &diag([0.0; DIM]),
        &[0.0; DIM],
        &diag([0.0; DIM]),
    )
    .unwrap_err();
    assert!(
        matches!(err, DiscretiseError::NotPositiveDefinite { pivot: 0, .. }),
        "{err}"
    );
}

const BLOBS: usize = 5;
const SIGMA: f64 = 0.03;

fn blob_centre(b: usize) -> [f64; DIM] {
    // Along a bent path in joint space, 0.5 rad between neighbours (~17 sigma).
    std::array::from_fn(|j| {
        let dir = [0.6, -0.3, 0.4, 0.2, -0.5, 0.3, 0.1][j];
        let bend = if j == 2 {
            0.2 * (b as f64 * 1.3).sin()
        } else {
            0.0
        };
        0.1 * j as f64 + 0.5 * b as f64 * dir / 1.0247 + bend
    })
}

fn blob_sample(b: usize, rng: &mut seed::Rng) -> [f64; DIM] {
    let c = blob_centre(b);
    std::array::from_fn(|j| c[j] + SIGMA * normal(rng))
}

/// Demonstrations walk blob 0 -> 4 (20 samples per blob) and reach the goal; exploration
/// episodes wander between neighbouring blobs.
fn blob_episodes(seed: u64) -> Vec<Episode> {
    let mut rng = seed::stream(seed, "test-blobs", 0);
    let mut eps = Vec::new();
    for id in 0..6 {
        let states = (0..BLOBS)
            .flat_map(|b| (0..20).map(move |_| b))
            .collect::<Vec<_>>();
        let states = states
            .into_iter()
            .map(|b| blob_sample(b, &mut rng))
            .collect();
        eps.push(Episode {
            id,
            demonstration: true,
            reached_goal: true,
            states,
        });
    }
    for id in 6..10 {
        let mut b: usize = rng.gen_range(0..BLOBS);
        let mut states = Vec::new();
        for _ in 0..12 {
            for _ in 0..10 {
                states.push(blob_sample(b, &mut rng));
            }
            b = if b == 0 {
                1
            } else if b == BLOBS - 1 {
                b - 1
            } else if rng.r#gen() {
                b + 1
            } else {
                b - 1
            };
        }
        eps.push(Episode {
            id,
            demonstration: false,
            reached_goal: false,
            states,
        });
    }
    eps
}

fn blob_params() -> DiscretiseParams {
    DiscretiseParams {
        components: BLOBS,
        restarts: 2,
        ..DiscretiseParams::default()
    }
}

#[test]
fn five_blob_path_is_recovered() {
    let eps = blob_episodes(3);
    let d = discretise(&eps, &blob_params(), 11).unwrap();
    assert_eq!(d.n_states(), BLOBS);
    assert_eq!(d.restarts_tried, 2);
    assert_eq!(d.restarts_failed, 0);
    assert!(d.log_likelihood.is_finite());

    // Label of each blob (the mixture's order is arbitrary); must be a permutation.
    let label: Vec<usize> = (0..BLOBS).map(|b| d.assign(&blob_centre(b))).collect();
    let mut sorted = label.clone();
    sorted.sort();
    assert_eq!(sorted, (0..BLOBS).collect::<Vec<_>>(), "labels {label:?}");
    for (b, &lb) in label.iter().enumerate() {
        let (m, c) = (d.means[lb], blob_centre(b));
        for j in 0..DIM {
            assert!(
                (m[j] - c[j]).abs() < 0.02,
                "blob {b} joint {j}: {} vs {}",
                m[j],
                c[j]
            );
            let var = d.covariances[lb][j][j];
            assert!(
                (var - SIGMA * SIGMA - 1e-4).abs() < 0.5 * SIGMA * SIGMA,
                "variance {var}"
            );
        }
        assert!((d.weights[lb] - 0.2).abs() < 0.05);
    }

    // Demonstrations visit the blobs in path order.
    for (e, s) in eps.iter().zip(&d.sequences) {
        if e.demonstration {
            assert_eq!(s, &label);
        }
    }

    // Threshold: recompute the min over consecutive pairs independently.
    let mut min = f64::INFINITY;
    for e in &eps {
        for w in e.states.windows(2) {
            let (a, b) = (d.assign(&w[0]), d.assign(&w[1]));
            let v = log_gaussian_overlap(
                &d.means[a],
                &d.covariances[a],
                &d.means[b],
                &d.covariances[b],
            )
            .unwrap();
            min = min.min(v);
        }
    }
    assert!(
        (d.threshold - min).abs() <= 1e-12 * min.abs(),
        "{} vs {min}",
        d.threshold
    );

    // Adjacency: symmetric, reflexive, neighbours on the path adjacent, blobs two apart not.
    for i in 0..BLOBS {
        assert!(d.adjacent[i][i]);
        for j in 0..BLOBS {
            assert_eq!(d.adjacent[i][j], d.adjacent[j][i]);
            assert_eq!(d.log_overlap[i][j].to_bits(), d.log_overlap[j][i].to_bits());
            assert_eq!(
                d.adjacent[i][j],
                i == j || d.log_overlap[i][j] >= d.threshold
            );
        }
    }
    for b in 0..BLOBS - 1 {
        assert!(d.adjacent[label[b]][label[b + 1]]);
    }
    for b in 0..BLOBS - 2 {
        assert!(!d.adjacent[label[b]][label[b + 2]]);
    }

    // Goal and reward: the last blob; reward sums to <= 1, rises along the path.
    assert_eq!(d.goal, label[BLOBS - 1]);
    let l1: f64 = d.reward.iter().map(|w| w.abs()).sum();
    assert!(l1 <= 1.0 + 1e-12, "{l1}");
    assert!(d.reward.iter().all(|&w| w > 0.0));
    for b in 0..BLOBS - 1 {
        assert!(
            d.reward[label[b]] < d.reward[label[b + 1]],
            "{:?}",
            d.reward
        );
    }
    // The median state (blob 2 of 0..4, two blobs from the goal) has exp(-sharpness) times
    // the goal's weight.
    let ratio = d.reward[label[2]] / d.reward[d.goal];
    assert!(
        (ratio - (-blob_params().reward_sharpness).exp()).abs() < 1e-12,
        "{ratio}"
    );

    // log_density is the log of sum_k w_k N(q; mu_k, S_k); N(q; mu, S) is an overlap with a
    // point mass (zero covariance), an independent route through the public API.
    let q = blob_sample(2, &mut seed::stream(5, "test-q", 0));
    let terms: Vec<f64> = (0..BLOBS)
        .map(|k| {
            d.weights[k].ln()
                + log_gaussian_overlap(&q, &[[0.0; DIM]; DIM], &d.means[k], &d.covariances[k])
                    .unwrap()
        })
        .collect();
    let m = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let direct = m + terms.iter().map(|t| (t - m).exp()).sum::<f64>().ln();
    assert!((d.log_density(&q) - direct).abs() < 1e-10);
    assert_eq!(d.assign(&q), label[2]);
    assert_eq!(d.assign_all(&[q, blob_centre(0)]), vec![label[2], label[0]]);
}

fn bits(d: &Discretisation) -> Vec<u64> {
    let mut v: Vec<u64> = Vec::new();
    v.extend(d.means.iter().flatten().map(|x| x.to_bits()));
    v.extend(
        d.covariances
            .iter()
            .flatten()
            .flatten()
            .map(|x| x.to_bits()),
    );
    v.extend(d.weights.iter().map(|x| x.to_bits()));
    v.extend(d.log_overlap.iter().flatten().map(|x| x.to_bits()));
    v.extend(d.reward.iter().map(|x| x.to_bits()));
    v.extend([
        d.log_likelihood.to_bits(),
        d.threshold.to_bits(),
        d.goal as u64,
    ]);
    v.extend(d.adjacent.iter().flatten().map(|&x| x as u64));
    v.extend(d.sequences.iter().flatten().map(|&x| x as u64));
    v
}

#[test]
fn same_seed_gives_identical_bits() {
    let eps = blob_episodes(4);
    let p = blob_params();
    let a = discretise(&eps, &p, 21).unwrap();
    let b = discretise(&eps, &p, 21).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a, b);
    // Another seed may order the components differently, but on well-separated blobs it
    // finds the same optimum.
    let c = discretise(&eps, &p, 22).unwrap();
    assert!((a.log_likelihood - c.log_likelihood).abs() < 1e-6);
}

#[test]
fn bad_input_gives_typed_errors() {
    let p = blob_params();
    let mut eps = blob_episodes(5);
    eps[7].states[13][4] = f64::NAN;
    // NaN != NaN, so match instead of assert_eq.
    match discretise(&eps, &p, 1).unwrap_err() {
        DiscretiseError::NonFiniteSample {
            episode_id: 7,
            sample_index: 13,
            joint: 4,
            value,
        } => {
            assert!(value.is_nan())
        }
        e => panic!("{e}"),
    }

    // Three distinct points (repeated) for five components.
    let pts: Vec<[f64; DIM]> = (0..30).map(|i| [(i % 3) as f64; DIM]).collect();
    let eps = vec![Episode {
        id: 0,
        demonstration: true,
        reached_goal: true,
        states: pts,
    }];
    let e = discretise(&eps, &p, 1).unwrap_err();
    assert_eq!(
        e,
        DiscretiseError::TooFewDistinctStates {
            distinct: 3,
            fit_samples: 30,
            components: 5
        }
    );
    assert!(e.to_string().contains("only 3 distinct") && e.to_string().contains("5 components"));

    let mut eps = blob_episodes(5);
    for e in &mut eps {
        e.reached_goal = false;
    }
    assert_eq!(
        discretise(&eps, &p, 1).unwrap_err(),
        DiscretiseError::NoSuccessfulDemonstration
    );

    assert_eq!(
        discretise(&[], &p, 1).unwrap_err(),
        DiscretiseError::NoSamples
    );
    let bad = DiscretiseParams {
        reg_covariance: 0.0,
        ..p.clone()
    };
    assert!(matches!(
        discretise(&blob_episodes(5), &bad, 1).unwrap_err(),
        DiscretiseError::InvalidParam {
            field: "reg_covariance",
            ..
        }
    ));
    // A joint-space goal beyond the samples' bound (every log-density -inf there) is refused,
    // not silently state 0.
    let far = DiscretiseParams {
        goal: GoalChoice::Joints([1e6; DIM]),
        ..p.clone()
    };
    assert!(matches!(
        discretise(&blob_episodes(5), &far, 1).unwrap_err(),
        DiscretiseError::InvalidParam { field: "goal", .. }
    ));
}

#[test]
fn all_failed_fits_are_counted_and_reported() {
    // One EM iteration can never meet the tolerance, so linfa returns NotConverged on every
    // restart at every regularisation level.
    let p = DiscretiseParams {
        max_iterations: 1,
        ..blob_params()
    };
    let mut seen = Vec::new();
    let err =
        discretise_observed(&blob_episodes(6), &p, 1, &mut |r| seen.push(r.clone())).unwrap_err();
    let attempts = p.restarts * (1 + MAX_REG_ESCALATIONS as usize);
    match &err {
        DiscretiseError::AllFitsFailed {
            attempts: a,
            max_reg_covariance,
            last_error,
        } => {
            assert_eq!(*a, attempts);
            assert!((max_reg_covariance - 1e-4 * 1e3).abs() < 1e-12);
            assert!(last_error.contains("did not converge"), "{last_error}");
        }
        e => panic!("{e}"),
    }
    assert_eq!(seen.len(), attempts);
    assert!(
        seen.iter()
            .all(|r| matches!(r.outcome, RestartOutcome::Failed { .. }))
    );
    assert_eq!(seen[attempts - 1].attempt, attempts - 1);
}

#[test]
fn nearly_degenerate_data_fits_thanks_to_regularisation() {
    // Joint 6 an exact linear function of joints 0 and 1: every blob lies in a 6-D subspace
    // and the empirical covariances are singular without the diagonal floor.
    let mut eps = blob_episodes(7);
    for e in &mut eps {
        for q in &mut e.states {
            q[6] = 0.5 * q[0] - 0.3 * q[1];
        }
    }
    let d = discretise(&eps, &blob_params(), 2).unwrap();
    assert_eq!(d.reg_covariance, 1e-4);
    for c in &d.covariances {
        assert!(c[6][6] >= 1e-4);
    }
    for (e, s) in eps.iter().zip(&d.sequences) {
        if e.demonstration {
            assert_eq!(s.len(), BLOBS);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Timing and reward-spread figures at the paper's size. Run with
// `cargo test --release --test main -- --ignored --nocapture discretise_timing`.

/// ~20,000 samples shaped like the recordings: 30 exploration episodes of 500 steps that leave
/// a common home configuration with smoothly varying velocity, then 33 demonstrations of
/// ~150 steps from states seen during exploration to a common goal configuration. Joint 5
/// follows joints 1 and 3 almost exactly (a stand-in for the spoon-horizontal constraint).
fn robot_like_episodes(seed: u64) -> Vec<Episode> {
    let mut rng = seed::stream(seed, "test-walks", 0);
    let lo = [-2.8, -1.7, -2.8, -3.0, -2.8, -0.0, -2.8];
    let hi = [2.8, 1.7, 2.8, -0.1, 2.8, 3.7, 2.8];
    let home = [0.0, -0.3, 0.0, -2.0, 0.0, 1.9, 0.8];
    let constrain = |q: &mut [f64; DIM], rng: &mut seed::Rng| {
        q[5] = 1.9 + 0.5 * q[1] - 0.5 * (q[3] + 2.0) + 1e-3 * normal(rng);
    };
    let mut eps = Vec::new();
    for id in 0..30 {
        let mut q = home;
        let mut v = [0.0; DIM];
        let mut states = Vec::new();
        for _ in 0..500 {
            for j in 0..DIM {
                v[j] = 0.98 * v[j] + 0.004 * normal(&mut rng);
                q[j] = (q[j] + v[j]).clamp(lo[j], hi[j]);
            }
            constrain(&mut q, &mut rng);
            states.push(q);
        }
        eps.push(Episode {
            id,
            demonstration: false,
            reached_goal: false,
            states,
        });
    }
    let goal = eps[3].states[400];
    for id in 30..63 {
        let walk = rng.gen_range(0..30);
        let mut q = eps[walk].states[rng.gen_range(0..500)];
        let n: usize = 140 + rng.gen_range(0..20);
        let mut states = Vec::new();
        for t in 0..n {
            let remaining = (n - t) as f64;
            for j in 0..DIM {
                q[j] += (goal[j] - q[j]) / remaining + 0.005 * normal(&mut rng);
            }
            constrain(&mut q, &mut rng);
            states.push(q);
        }
        eps.push(Episode {
            id,
            demonstration: true,
            reached_goal: true,
            states,
        });
    }
    eps
}

/// Soft value iteration (reward on the current state, gamma): `next[s]` lists the next state
/// of each action in `s`. Returns, per state, (next state, probability) for every action.
fn soft_policy(next: &[Vec<usize>], reward: &[f64], gamma: f64) -> Vec<Vec<(usize, f64)>> {
    let k = reward.len();
    let mut v = vec![0.0; k];
    for _ in 0..5000 {
        let new: Vec<f64> = (0..k)
            .map(|s| {
                let q: Vec<f64> = next[s].iter().map(|&t| reward[s] + gamma * v[t]).collect();
                let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                m + q.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
            })
            .collect();
        let diff = new
            .iter()
            .zip(&v)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        v = new;
        if diff < 1e-12 {
            break;
        }
    }
    (0..k)
        .map(|s| {
            next[s]
                .iter()
                .map(|&t| (t, (reward[s] + gamma * v[t] - v[s]).exp()))
                .collect()
        })
        .collect()
}

/// Breadth-first hop counts to `goal` over the action lists.
fn shortest_hops(next: &[Vec<usize>], goal: usize) -> Vec<usize> {
    let k = next.len();
    let mut hops = vec![usize::MAX; k];
    hops[goal] = 0;
    let mut frontier = vec![goal];
    let mut h = 0;
    while !frontier.is_empty() {
        h += 1;
        let mut new = Vec::new();
        for s in 0..k {
            if hops[s] == usize::MAX && next[s].iter().any(|t| frontier.contains(t)) {
                hops[s] = h;
                new.push(s);
            }
        }
        frontier = new;
    }
    hops
}

/// Expected number of steps to reach `goal` under `policy` (value iteration on hitting times).
fn mean_steps_to_goal(policy: &[Vec<(usize, f64)>], goal: usize) -> f64 {
    let k = policy.len();
    let mut t = vec![0.0; k];
    for _ in 0..200_000 {
        let next: Vec<f64> = (0..k)
            .map(|s| {
                if s == goal {
                    0.0
                } else {
                    1.0 + policy[s].iter().map(|&(u, p)| p * t[u]).sum::<f64>()
                }
            })
            .collect();
        let diff = next
            .iter()
            .zip(&t)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        t = next;
        if diff < 1e-9 {
            break;
        }
    }
    t.iter().sum::<f64>() / (k - 1) as f64
}

#[test]
#[ignore = "timing run at paper size (40 components, ~20,000 samples); use --release"]
fn discretise_timing() {
    let eps = robot_like_episodes(1);
    let n: usize = eps.iter().map(|e| e.states.len()).sum();
    let p = DiscretiseParams::default();
    let start = std::time::Instant::now();
    let mut last = start;
    let d = discretise_observed(&eps, &p, 42, &mut |r| {
        let now = std::time::Instant::now();
        println!(
            "restart {} (reg {:e}): {:.2} s, {:?}",
            r.attempt,
            r.reg_covariance,
            (now - last).as_secs_f64(),
            r.outcome
        );
        last = now;
    })
    .unwrap();
    let total = start.elapsed().as_secs_f64();
    println!(
        "samples {n}, components {}, total {total:.2} s",
        d.n_states()
    );
    println!(
        "log-likelihood {:.4}, restarts tried {} failed {}, threshold {:.3}, goal {}",
        d.log_likelihood, d.restarts_tried, d.restarts_failed, d.threshold, d.goal
    );
    let degree: Vec<usize> = d
        .adjacent
        .iter()
        .map(|r| r.iter().filter(|&&a| a).count())
        .collect();
    println!(
        "adjacency degree (incl. self): min {} max {} mean {:.1}",
        degree.iter().min().unwrap(),
        degree.iter().max().unwrap(),
        degree.iter().sum::<usize>() as f64 / degree.len() as f64
    );
    let h: u64 = bits(&d).iter().fold(0xCBF2_9CE4_8422_2325, |h, &b| {
        (h ^ b).wrapping_mul(0x100_0000_01B3)
    });
    println!("output hash {h:016x}");

    // Two ways the MDP may restrict moves to adjacent states: (a) only adjacent targets are
    // actions (the action count varies with the state), (b) all K targets are actions and a
    // non-adjacent one leaves the robot where it is.
    let k = d.n_states();
    let only_adjacent: Vec<Vec<usize>> = (0..k)
        .map(|s| (0..k).filter(|&t| d.adjacent[s][t]).collect())
        .collect();
    let stay_if_not: Vec<Vec<usize>> = (0..k)
        .map(|s| {
            (0..k)
                .map(|t| if d.adjacent[s][t] { t } else { s })
                .collect()
        })
        .collect();
    let hops = shortest_hops(&only_adjacent, d.goal);
    println!(
        "shortest path to goal: mean {:.2} hops, max {}",
        hops.iter().sum::<usize>() as f64 / (k - 1) as f64,
        hops.iter().max().unwrap()
    );
    let mut one_hot = vec![0.0; k];
    one_hot[d.goal] = 1.0;
    let mut rewards: Vec<(String, Vec<f64>)> = [0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0]
        .iter()
        .map(|&s| {
            (
                format!("sharpness {s}"),
                ilirl_robot::discretise::reward_weights(&d.log_overlap, d.goal, s).unwrap(),
            )
        })
        .collect();
    rewards.push(("one-hot goal".to_string(), one_hot));
    for (name, w) in &rewards {
        let mut sorted = w.clone();
        sorted.sort_by(f64::total_cmp);
        let median = 0.5 * (sorted[k / 2 - 1] + sorted[k / 2]);
        let steps_a = mean_steps_to_goal(&soft_policy(&only_adjacent, w, 0.9), d.goal);
        let steps_b = mean_steps_to_goal(&soft_policy(&stay_if_not, w, 0.9), d.goal);
        println!(
            "{name:>14}: w_goal {:.4}, median {:.4}, goal/median {:>7.1}, min {:.1e}; soft policy mean steps to goal: (a) {steps_a:.1} (b) {steps_b:.1}",
            w[d.goal],
            median,
            w[d.goal] / median,
            sorted[0]
        );
    }
    let uniform: Vec<Vec<(usize, f64)>> = only_adjacent
        .iter()
        .map(|ts| ts.iter().map(|&t| (t, 1.0 / ts.len() as f64)).collect())
        .collect();
    println!(
        "uniform random walk over adjacent states: mean steps to goal {:.1}",
        mean_steps_to_goal(&uniform, d.goal)
    );
}
