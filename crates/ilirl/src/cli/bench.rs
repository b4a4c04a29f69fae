//! `ilirl bench`: timing figures of the learning core (not a test: numbers to read).

use std::time::Instant;

use clap::Args;

use crate::experiment::run::{DEFAULT_TOL, initial_weights};
use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::{Optimizer, SoftSolver, SoftViParams};
use ilirl_core::seed;
use ilirl_core::teach::{FeatureEstimate, LearnerStart, Strategy, Teacher, TrainConfig, train};

/// Print timings: the learning core's inner loops at each vector width the machine has, a cold soft value iteration on grid 1, full online runs (soft VI, the
/// learner's feature expectation and the error metric at each of 100 steps) per strategy, and
/// the robot simulation's speed against real time.
///
/// Example: cargo run --release -- bench --runs 50
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Training runs to time per strategy, 1 to 10000 (the inner loops are timed over 40 times
    /// as many calls).
    #[arg(long, default_value_t = 50)]
    runs: usize,
}

/// Most `--runs`: 10^4 runs of every strategy and start take hours already.
pub const MAX_RUNS: usize = 10_000;

fn time<T>(n: usize, mut f: impl FnMut(usize) -> T) -> f64 {
    let t = Instant::now();
    for i in 0..n {
        std::hint::black_box(f(i));
    }
    t.elapsed().as_secs_f64() / n as f64
}

impl BenchArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let runs = self.runs;
        if !(1..=MAX_RUNS).contains(&runs) {
            anyhow::bail!("--runs must be between 1 and {MAX_RUNS}, got {runs}");
        }
        let soft_vi = SoftViParams {
            tol: DEFAULT_TOL,
            ..SoftViParams::default()
        }
        .check()?;
        outln!(
            "ilirl bench ({} runs each, tolerance {DEFAULT_TOL:e}, one thread)",
            runs
        )?;
        for env in [EnvName::Grid1, EnvName::Hanoi] {
            let task = build_task(env, Variant::default(), soft_vi, 0)?;
            let mdp = &task.mdp;
            let d = mdp.n_features();
            let mut solver = SoftSolver::new(mdp, soft_vi);
            let cold = time(runs, |i| {
                solver.reset();
                solver
                    .solve(&mdp.reward(&initial_weights(0, i, d)))
                    .map(|_| ())
            });
            outln!("{:6} cold soft VI: {:8.3} ms", env.name(), cold * 1e3)?;
            for start in [LearnerStart::Minibatch, LearnerStart::Global] {
                let config = TrainConfig {
                    soft_vi,
                    estimate: FeatureEstimate::Exact,
                    rate: Optimizer::InverseT,
                    learner_start: start,
                    keep_weights: false,
                    ..TrainConfig::default()
                };
                for strategy in [
                    Strategy::Teacher(Teacher::Random),
                    Strategy::Batch,
                    Strategy::SelfPaced { lambda_step: 0.01 },
                ] {
                    let mut steps = 0usize;
                    let mut work = (0usize, 0usize);
                    let per_run = time(runs, |i| {
                        let h = train(
                            &task,
                            strategy,
                            initial_weights(0, i, d),
                            &config,
                            &mut seed::stream(0, "order", i as u64),
                            &mut seed::stream(0, "rollouts", i as u64),
                        );
                        steps += h.as_ref().map_or(0, |h| h.taken.len());
                        if let Ok(h) = &h {
                            work.0 += h.solver_work.bellman_evaluations;
                            work.1 += h.solver_work.factorisations;
                        }
                        h.map(|_| ())
                    });
                    outln!(
                        "{:6} online run, {:10} learner start {:9}: {:8.3} ms/run ({:.1} steps, {:6.1} us/step, {:.1} Bellman evaluations and {:.2} factorisations per solve)",
                        env.name(),
                        strategy.name(),
                        format!("{start:?}").to_lowercase(),
                        per_run * 1e3,
                        steps as f64 / runs as f64,
                        per_run * 1e6 / (steps as f64 / runs as f64).max(1.0),
                        work.0 as f64 / (steps + runs) as f64,
                        work.1 as f64 / (steps + runs) as f64,
                    )?;
                }
            }
        }
        kernels(soft_vi, runs)?;
        // Physics: the default scene with the arm moving and the ball in the tray, one thread.
        let simulated = 20.0;
        let speed = ilirl_sim::measure_speed(simulated)?;
        outln!(
            "physics: {simulated:.0} s of the Panda + spoon + ball scene (dt 1/240 s, 8 solver iterations) at {speed:.1}x real time on one thread"
        )?;
        Ok(())
    }
}

/// The inner loops one online step is made of, on grid 1 with w0 of seed 0, at every vector
/// width this machine runs (the results are the same at each; see `irl::simd`).
fn kernels(soft_vi: ilirl_core::irl::SoftVi, runs: usize) -> anyhow::Result<()> {
    use ilirl_core::irl::band::{BandLu, BandOrdering};
    use ilirl_core::irl::occupancy::visitation_finite;
    use ilirl_core::irl::simd;
    use ilirl_core::irl::soft_vi::fill_policy_matrix;

    let task = build_task(EnvName::Grid1, Variant::default(), soft_vi, 0)?;
    let mdp = &task.mdp;
    let reward = mdp.reward(&initial_weights(0, 0, mdp.n_features()));
    let mut solver = SoftSolver::new(mdp, soft_vi);
    solver.solve(&reward)?;
    let mut p_values = vec![0.0; mdp.policy_pattern().1.len()];
    fill_policy_matrix(mdp, solver.policy(), &mut p_values);
    let (row_start, cols) = mdp.policy_pattern();
    let ordering = BandOrdering::for_pattern(mdp.n_states(), row_start, cols);
    let mut lu = BandLu::new(&ordering);
    let reps = runs.saturating_mul(40);
    outln!(
        "grid1  inner loops, us per call ({reps} calls): warm solve at the same reward (a zero first-order step, one Bellman evaluation) | banded LU factorisation (bandwidths {:?}) | LU solve | visitation, H = {}",
        ordering.bandwidths(),
        task.horizon
    )?;
    for width in simd::available() {
        let (bellman, factor, solve, visits) = simd::with_width(width, || {
            let bellman = time(reps, |_| solver.solve(&reward).map(|_| ()));
            let factor = time(reps, |_| {
                lu.factor_i_minus_gamma_p(mdp.gamma(), row_start, cols, &p_values)
            });
            let mut b = vec![0.0; mdp.n_states()];
            let mut scratch = Vec::new();
            let solve = time(reps, |i| {
                b.fill(i as f64);
                lu.solve(&mut b, &mut scratch)
            });
            let visits = time(reps, |_| {
                visitation_finite(mdp, &p_values, &[mdp.start()], task.horizon)
            });
            (bellman, factor, solve, visits)
        });
        outln!(
            "  {:8}  {:8.2} | {:8.2} | {:8.2} | {:8.2}",
            width.name(),
            bellman * 1e6,
            factor * 1e6,
            solve * 1e6,
            visits * 1e6
        )?;
    }
    Ok(())
}
