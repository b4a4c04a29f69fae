//! The command line (clap derive): parse, validate into a config, run. clap structs never leave
//! this module. Uses everything below; nothing imports it but `main`.

/// `println!` that returns the write error (a closed or full standard output) as an
/// `anyhow::Error` whose chain holds the `io::Error`, instead of panicking; `main` treats a
/// broken pipe as the reader's choice.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
            .map_err(|e| anyhow::Error::new(e).context("writing to standard output"))
    }};
}

/// `print!` as [`outln!`] does it.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
            .map_err(|e| anyhow::Error::new(e).context("writing to standard output"))
    }};
}

mod bench;
mod check;
mod experiment;
mod mdp;
mod merge;
mod paper;
mod progress;
mod robot;
mod simulate;

use anyhow::Context as _;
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
    Merge(merge::MergeArgs),
    Simulate(simulate::SimulateArgs),
    Robot(robot::RobotArgs),
}

/// The environment variable that chooses the hot loops' instruction set: `portable`, `avx2`
/// or `avx512` (default: the widest this machine has).
pub const SIMD_ENV_VAR: &str = "ILIRL_SIMD";

impl Cli {
    /// Run the command; `Err` is a usage, input or file error (exit code 2).
    pub fn run(self) -> anyhow::Result<std::process::ExitCode> {
        let ok = std::process::ExitCode::SUCCESS;
        // A bad ILIRL_SIMD is a usage error, reported before any work.
        if let Ok(name) = std::env::var(SIMD_ENV_VAR) {
            let width = ilirl_core::irl::simd::Width::parse(&name)
                .with_context(|| format!("{SIMD_ENV_VAR}={name}"))?;
            ilirl_core::irl::simd::set_default(width);
        }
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
            Some(Command::Merge(a)) => a.run().map(|()| ok),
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

fn parse_learner_start(s: &str) -> Result<ilirl_core::teach::LearnerStart, String> {
    match s {
        "minibatch" => Ok(ilirl_core::teach::LearnerStart::Minibatch),
        "global" => Ok(ilirl_core::teach::LearnerStart::Global),
        _ => Err(format!("expected minibatch or global, got {s:?}")),
    }
}
