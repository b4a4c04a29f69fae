//! The command line (clap derive): parse, validate into a config, run. clap structs never leave
//! this module. Uses everything below; nothing imports it but `main`.

mod bench;
mod experiment;
mod mdp;
mod paper;
mod progress;

use clap::{Parser, Subcommand};

/// Interaction-limited inverse reinforcement learning: curriculum (CIRL) and self-paced (SPIRL)
/// MaxEnt IRL on the paper's environments.
///
/// With no subcommand, runs the main job: `ilirl paper` on built-in defaults.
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
}

impl Cli {
    pub fn run(self) -> anyhow::Result<()> {
        match self.command {
            None => paper::PaperArgs::default().run(),
            Some(Command::Experiment(a)) => a.run(),
            Some(Command::Paper(a)) => a.run(),
            Some(Command::Mdp(a)) => a.run(),
            Some(Command::Bench(a)) => a.run(),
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
