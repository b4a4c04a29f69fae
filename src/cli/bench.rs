//! `ilirl bench`: timing figures of the learning core (not a test: numbers to read).

use std::time::Instant;

use clap::Args;

use crate::experiment::env::{EnvName, Variant, build_task};
use crate::experiment::run::{DEFAULT_TOL, initial_weights};
use crate::irl::{LearningRate, SoftSolver, SoftViParams};
use crate::seed;
use crate::teach::{FeatureEstimate, LearnerStart, Strategy, Teacher, TrainConfig, train};

/// Print timings: a cold soft value iteration on grid 1, full online runs (soft VI, the
/// learner's feature expectation and the error metric at each of 100 steps) per strategy, and
/// the robot simulation's speed against real time.
///
/// Example: cargo run --release -- bench --runs 50
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Training runs to time per strategy.
    #[arg(long, default_value_t = 50)]
    runs: usize,
}

fn time<T>(n: usize, mut f: impl FnMut(usize) -> T) -> f64 {
    let t = Instant::now();
    for i in 0..n {
        std::hint::black_box(f(i));
    }
    t.elapsed().as_secs_f64() / n as f64
}

impl BenchArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let runs = self.runs.max(1);
        let soft_vi = SoftViParams {
            tol: DEFAULT_TOL,
            ..SoftViParams::default()
        }
        .check()?;
        println!(
            "ilirl bench ({} runs each, tolerance {DEFAULT_TOL:e}, one thread)",
            runs
        );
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
            println!("{:6} cold soft VI: {:8.3} ms", env.name(), cold * 1e3);
            for start in [LearnerStart::Minibatch, LearnerStart::Global] {
                let config = TrainConfig {
                    soft_vi,
                    estimate: FeatureEstimate::Exact,
                    rate: LearningRate::InverseT,
                    learner_start: start,
                    keep_weights: false,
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
                    println!(
                        "{:6} online run, {:10} learner start {:9}: {:8.3} ms/run ({:.1} steps, {:6.1} us/step, {:.1} Bellman evaluations and {:.2} factorisations per solve)",
                        env.name(),
                        strategy.name(),
                        format!("{start:?}").to_lowercase(),
                        per_run * 1e3,
                        steps as f64 / runs as f64,
                        per_run * 1e6 / (steps as f64 / runs as f64).max(1.0),
                        work.0 as f64 / (steps + runs) as f64,
                        work.1 as f64 / (steps + runs) as f64,
                    );
                }
            }
        }
        // Physics: the default scene with the arm moving and the ball in the tray, one thread.
        let simulated = 20.0;
        let speed = crate::sim::measure_speed(simulated)?;
        println!(
            "physics: {simulated:.0} s of the Panda + spoon + ball scene (dt 1/240 s, 8 solver iterations) at {speed:.1}x real time on one thread"
        );
        Ok(())
    }
}
