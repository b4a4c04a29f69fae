//! The command line (clap derive): parse, validate into a config, run. clap structs never leave
//! this module. Uses everything below; nothing imports it but `main`.

mod bench;
mod check;
mod experiment;
mod mdp;
mod paper;
mod progress;
mod robot;
mod simulate;

use clap::{Parser, Subcommand};

/// Interaction-limited inverse reinforcement learning: curriculum (CIRL) and self-paced (SPIRL)
/// MaxEnt IRL on the paper's environments.
///
/// With no subcommand, runs the main job on built-in defaults: `ilirl robot` (simulated
/// demonstrations, GMM, CIRL/SPIRL, rollouts; recordings/panda_demos.mcap and
/// recordings/panda.rrd), then `ilirl paper` (recordings/paper.rrd).
#[derive(Debug, Parser)]
#[command(name = "ilirl", version, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    Experiment(experiment::ExperimentArgs),
    Paper(paper::PaperArgs),
    #[command(subcommand)]
    Mdp(mdp::MdpCommand),
    Bench(bench::BenchArgs),
    Check(check::CheckArgs),
    Simulate(simulate::SimulateArgs),
    Robot(robot::RobotArgs),
}

impl Cli {
    /// Run the command; `Err` is a usage, input or file error (exit code 2).
    pub fn run(self) -> anyhow::Result<std::process::ExitCode> {
        let ok = std::process::ExitCode::SUCCESS;
        // A bad ILIRL_SIMD is a usage error, reported before any work.
        crate::irl::simd::requested().map_err(anyhow::Error::msg)?;
        match self.command {
            None => {
                robot::RobotArgs::main_job().run()?;
                paper::PaperArgs::main_job().run().map(|()| ok)
            }
            Some(Command::Experiment(a)) => a.run().map(|()| ok),
            Some(Command::Paper(a)) => a.run().map(|()| ok),
            Some(Command::Mdp(a)) => a.run().map(|()| ok),
            Some(Command::Bench(a)) => a.run().map(|()| ok),
            Some(Command::Check(a)) => a.run(),
            Some(Command::Simulate(a)) => a.run().map(|()| ok),
            Some(Command::Robot(a)) => a.run().map(|()| ok),
        }
    }
}

/// Run `f` on a rayon pool of `threads` threads (the global pool when `None`).
fn with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> anyhow::Result<T> {
    match threads {
        None => Ok(f()),
        Some(0) => anyhow::bail!("--threads must be at least 1"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()?
            .install(f)),
    }
}

fn parse_learner_start(s: &str) -> Result<crate::teach::LearnerStart, String> {
    match s {
        "minibatch" => Ok(crate::teach::LearnerStart::Minibatch),
        "global" => Ok(crate::teach::LearnerStart::Global),
        _ => Err(format!("expected minibatch or global, got {s:?}")),
    }
}
