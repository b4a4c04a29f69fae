//! `ilirl check`: assert on the metrics logged in a recording.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use ilirl_record::check::{self, Term, closest};
use ilirl_record::read::RrdScalars;

/// Read the scalars logged in a .rrd file back and check expectations about them: reducers
/// last, first, min, max, mean over an entity path, compared with <, <=, >, >=, ==, != to a
/// number or another reducer. Exits 0 when all hold, 1 when one fails, 2 on a bad file or
/// expression.
///
/// Example: ilirl check grid1.rrd --expect 'last(metrics/r-cirl/feature_error) < last(metrics/random/feature_error)' --expect 'max(metrics/batch/feature_error) <= 5'
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The recording.
    file: PathBuf,
    /// An expectation; repeat for several.
    #[arg(long = "expect")]
    expectations: Vec<String>,
    /// List the scalar entity paths in the file.
    #[arg(long)]
    list: bool,
}

impl CheckArgs {
    /// Runs the check; `Err` means a bad file or expression (exit 2).
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let name = self.file.display().to_string();
        let parsed: Vec<check::Expectation> = self
            .expectations
            .iter()
            .map(|e| check::parse(e))
            .collect::<Result<_, _>>()?;
        if !self.list && parsed.is_empty() {
            anyhow::bail!("nothing to do: pass --expect 'EXPR' (one or more) or --list");
        }
        let rrd = RrdScalars::open(&self.file)?;
        if self.list {
            // A reader that stops early (`| head`, `| grep -q`) closes the pipe: that ends the
            // listing, it is not an error.
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            for p in rrd.paths() {
                match writeln!(out, "{p}") {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                        return Ok(ExitCode::SUCCESS);
                    }
                    Err(e) => return Err(e.into()),
                }
            }
            drop(out);
            if parsed.is_empty() {
                return Ok(ExitCode::SUCCESS);
            }
        }
        let value = |t: &Term| -> anyhow::Result<f64> {
            match t {
                Term::Number(x) => Ok(*x),
                Term::Reduce { reducer, path } => {
                    if !rrd.paths().iter().any(|p| p == path) {
                        anyhow::bail!(
                            "{name}: no scalar entity {path:?}; closest: {}",
                            closest(path, rrd.paths(), 3).join(", ")
                        );
                    }
                    let values: Vec<f64> = rrd.series(path)?.into_iter().map(|(_, v)| v).collect();
                    reducer.apply(&values).ok_or_else(|| {
                        anyhow::anyhow!(
                            "{name}: entity {path:?} has no values on the step timeline"
                        )
                    })
                }
            }
        };
        // Evaluate everything first, so a bad path fails before any table is printed.
        let values: Vec<(f64, f64)> = parsed
            .iter()
            .map(|e| Ok((value(&e.left)?, value(&e.right)?)))
            .collect::<anyhow::Result<_>>()?;
        let mut failed = 0;
        outln!("| expectation | left | right | result |\n|---|---|---|---|")?;
        for (e, &(a, b)) in parsed.iter().zip(&values) {
            let ok = e.op.holds(a, b);
            failed += usize::from(!ok);
            outln!(
                "| `{}` | {a:.6} | {b:.6} | {} |",
                e.text,
                if ok { "pass" } else { "FAIL" }
            )?;
        }
        outln!("{} passed, {} failed", parsed.len() - failed, failed)?;
        Ok(if failed == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}
