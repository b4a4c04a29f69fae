//! `ilirl mdp export|solve`: the JSON file format for tabular MDPs.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, Subcommand};
use serde::Serialize;

use ilirl_core::env::{EnvName, Variant, build_task};
use ilirl_core::irl::occupancy::try_feature_expectation;
use ilirl_core::irl::{Horizon, SoftSolver, SoftViParams};
use ilirl_io::{atomic, mdp_json};

#[derive(Debug, Subcommand)]
pub enum MdpCommand {
    Export(ExportArgs),
    Solve(SolveArgs),
}

/// Write a built-in environment as an MDP JSON file, with its true weights and demonstrations.
///
/// Example: ilirl mdp export grid1 --out grid1.json
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// grid1, grid2, grid3 or hanoi.
    env: String,
    /// Output file (standard output if absent).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Solve an MDP JSON file by soft value iteration for given weights; prints
/// {"value": [S], "policy": [S][A], "feature_expectation": [d]} (policy 0 on unavailable
/// actions; the feature expectation from the file's start distribution over its horizon).
/// A result that is not finite (weights or features too large for f64) is an error, exit 2.
/// Standard error names the method that solved it: `newton (banded LU)`, or `sweeps` when
/// the banded LU would not fit in memory or cost more than value iteration's sweeps.
///
/// Example: ilirl mdp solve grid1.json --weights 0.1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0.9
#[derive(Debug, Args)]
pub struct SolveArgs {
    file: PathBuf,
    /// Comma-separated reward weights, one per feature (default: the file's true_weights).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    weights: Option<Vec<f64>>,
    /// Bound on the error of the policy probabilities.
    #[arg(long, default_value_t = 1e-8)]
    tol: f64,
    /// Most memory reading and solving the file may take: bytes, or a number with KiB, MiB,
    /// GiB or TiB (sizes over it are refused before they allocate).
    #[arg(long, default_value = "4GiB", value_parser = parse_bytes)]
    max_memory: u64,
}

/// `4GiB`, `512MiB`, `1.5GiB` or a plain byte count.
fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (num, unit) = t.split_at(t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len()));
    let scale: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kib" => 1 << 10,
        "m" | "mib" => 1 << 20,
        "g" | "gib" => 1 << 30,
        "t" | "tib" => 1 << 40,
        other => return Err(format!("unknown unit {other:?} (use KiB, MiB, GiB or TiB)")),
    };
    let x: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a size such as 4GiB"))?;
    let bytes = x * scale as f64;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("{text:?} is not a size between 1 byte and 16 EiB"));
    }
    Ok(bytes as u64)
}

impl MdpCommand {
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            MdpCommand::Export(a) => a.run(),
            MdpCommand::Solve(a) => a.run(),
        }
    }
}

impl ExportArgs {
    fn run(self) -> anyhow::Result<()> {
        let env = EnvName::parse(&self.env)?;
        let task = build_task(env, Variant::default(), SoftViParams::default().check()?, 0)?;
        let doc = mdp_json::to_json(
            &task.mdp,
            Horizon::Finite(task.horizon),
            Some(&task.true_weights),
            &task.demos,
        );
        let text = serde_json::to_string(&doc)?;
        match &self.out {
            Some(path) => {
                atomic::write_bytes(path, text.as_bytes())?;
                eprintln!(
                    "wrote {} ({} states, {} actions)",
                    path.display(),
                    doc.n_states,
                    doc.n_actions
                );
            }
            None => outln!("{text}")?,
        }
        Ok(())
    }
}

#[derive(Serialize)]
struct Solution {
    value: Vec<f64>,
    policy: Vec<Vec<f64>>,
    feature_expectation: Vec<f64>,
}

impl SolveArgs {
    fn run(self) -> anyhow::Result<()> {
        if !(self.tol.is_finite() && self.tol > 0.0) {
            bail!("--tol must be a finite number > 0, got {}", self.tol);
        }
        let name = self.file.display().to_string();
        let budget = mdp_json::MemoryBudget {
            max_bytes: self.max_memory,
        };
        let file = mdp_json::read_file(&self.file, budget)?;
        let mdp = &file.mdp;
        let weights = match (self.weights, &file.true_weights) {
            (Some(w), _) => w,
            (None, Some(w)) => w.clone(),
            (None, None) => bail!("{name} has no true_weights; pass --weights w1,w2,..."),
        };
        if weights.len() != mdp.n_features() {
            bail!(
                "--weights has {} entries, {name} has {} features",
                weights.len(),
                mdp.n_features()
            );
        }
        if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
            bail!("--weights entry {i} is not finite");
        }
        // |d log pi| <= 2 * value error <= 2 * residual / (1 - gamma), and pi <= 1.
        let residual_tol = self.tol * (1.0 - mdp.gamma()) / 2.0;
        let params = SoftViParams {
            tol: residual_tol,
            ..SoftViParams::default()
        }
        .check()
        .with_context(|| format!("--tol {}", self.tol))?;
        let mut solver = SoftSolver::new(mdp, params);
        solver
            .solve(&mdp.reward(&weights))
            .with_context(|| format!("{name}: solving"))?;
        let n_a = mdp.n_actions();
        let policy = solver.policy();
        let mu = try_feature_expectation(mdp, policy, mdp.start(), file.horizon)
            .with_context(|| format!("{name}: feature expectation"))?;
        let stats = solver.stats();
        eprintln!(
            "{name}: solved by {}: {} Bellman evaluations, {} factorisations",
            stats.method.name(),
            stats.bellman_evaluations,
            stats.factorisations
        );
        let out = Solution {
            value: solver.value().to_vec(),
            policy: policy.chunks(n_a).map(<[f64]>::to_vec).collect(),
            feature_expectation: mu,
        };
        outln!("{}", serde_json::to_string(&out)?)?;
        Ok(())
    }
}
