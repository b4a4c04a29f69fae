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
mod fuzz;
mod mdp;
mod merge;
mod paper;
mod progress;
mod robot;
mod simulate;
mod sweep;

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
    Fuzz(fuzz::FuzzArgs),
    Paper(paper::PaperArgs),
    #[command(subcommand)]
    Mdp(mdp::MdpCommand),
    Bench(bench::BenchArgs),
    Check(check::CheckArgs),
    Merge(merge::MergeArgs),
    Simulate(simulate::SimulateArgs),
    Sweep(sweep::SweepArgs),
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
            Some(Command::Fuzz(a)) => a.run(),
            Some(Command::Paper(a)) => a.run().map(|()| ok),
            Some(Command::Mdp(a)) => a.run().map(|()| ok),
            Some(Command::Bench(a)) => a.run().map(|()| ok),
            Some(Command::Check(a)) => a.run(),
            Some(Command::Merge(a)) => a.run().map(|()| ok),
            Some(Command::Simulate(a)) => a.run().map(|()| ok),
            Some(Command::Sweep(a)) => a.run().map(|()| ok),
            Some(Command::Robot(a)) => a.run().map(|()| ok),
        }
    }
}

/// Most worker threads `--threads` accepts. Results never depend on the count, and more
/// threads than cores only cost memory: 1024 is far above the cores of any machine this runs
/// on, and low enough that the pool starts at once within common per-user thread limits
/// (20,000 threads took over a minute to fail with "Resource temporarily unavailable").
pub const MAX_THREADS: usize = 1024;

/// The worker pool of a subcommand with `--threads`: checked and started before any work.
struct Pool(Option<rayon::ThreadPool>);

impl Pool {
    /// A pool of `threads` workers (`None`: rayon's global pool, one thread per core).
    /// `--threads` must be in 1..=[`MAX_THREADS`]; a pool the system cannot start is an error
    /// naming the flag.
    fn new(threads: Option<usize>) -> anyhow::Result<Pool> {
        let Some(n) = check_threads(threads)? else {
            return Ok(Pool(None));
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .with_context(|| {
                format!("--threads {n}: cannot start {n} worker threads; use fewer")
            })?;
        Ok(Pool(Some(pool)))
    }

    /// Run `f` on the pool.
    fn install<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        match &self.0 {
            None => f(),
            Some(pool) => pool.install(f),
        }
    }

    /// Threads the work runs on.
    fn threads(&self) -> usize {
        self.0.as_ref().map_or_else(
            rayon::current_num_threads,
            rayon::ThreadPool::current_num_threads,
        )
    }
}

/// Check, before any work, that a file can be written at each of `paths` (its directory made
/// and a temporary file created there); nothing is left behind but the directories.
fn check_outputs(paths: &[Option<&std::path::Path>]) -> anyhow::Result<()> {
    for path in paths.iter().flatten() {
        let (pending, file) = ilirl_io::atomic::PendingFile::create(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        drop(file);
        // Dropping the guard removes its temporary file.
        drop(pending);
    }
    Ok(())
}

/// `--threads` in 1..=[`MAX_THREADS`] (or absent).
fn check_threads(threads: Option<usize>) -> anyhow::Result<Option<usize>> {
    match threads {
        Some(n) if !(1..=MAX_THREADS).contains(&n) => {
            anyhow::bail!("--threads must be between 1 and {MAX_THREADS}, got {n}")
        }
        t => Ok(t),
    }
}

fn parse_learner_start(s: &str) -> Result<ilirl_core::teach::LearnerStart, String> {
    ilirl_core::teach::LearnerStart::parse(s)
        .ok_or_else(|| format!("expected minibatch or global, got {s:?}"))
}
