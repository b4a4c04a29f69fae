//! `ilirl check`: assert on the metrics logged in a recording.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use ilirl_record::check::{self, Term, closest};
use ilirl_record::read::{Checksum, Completeness, Integrity, RrdError, RrdScalars};

/// Read the scalars logged in a .rrd file back and check expectations about them: reducers
/// last, first, min, max, mean over an entity path, compared with <, <=, >, >=, ==, != to a
/// number or another reducer. Exits 0 when all hold, 1 when one fails, 2 on a bad file or
/// expression. The file must be complete and intact (its framing, footer, every message and
/// ilirl's checksum are checked first); an incomplete or corrupt one is an error unless
/// `--allow-truncated` is given.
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
    /// Check what is intact of an incomplete or corrupt recording (a crashed run, a partial
    /// copy): the messages before the first damage. The output says how much was read. A
    /// checksum mismatch is refused all the same (it does not say where the change is).
    #[arg(long)]
    allow_truncated: bool,
}

/// What the output says about a file that was not read whole; `None` for a complete one.
fn damage_note(name: &str, i: &Integrity) -> Option<String> {
    let damage = i.damage.as_ref()?;
    let percent = 100.0 * i.read_bytes as f64 / i.file_bytes.max(1) as f64;
    let verified = match i.checksum {
        Checksum::Verified { .. } => "checksum verified",
        Checksum::Absent | Checksum::NotReached => "not covered by a checksum",
    };
    Some(format!(
        "{name}: incomplete or corrupt ({damage}); read {} messages, {} of {} bytes ({percent:.1}%, {verified}): what follows comes from that part only",
        i.messages, i.read_bytes, i.file_bytes
    ))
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
        let completeness = if self.allow_truncated {
            Completeness::AllowDamaged
        } else {
            Completeness::Require
        };
        let rrd = match RrdScalars::open_with(&self.file, completeness) {
            Ok(rrd) => rrd,
            Err(e @ RrdError::Damaged { messages, .. }) if messages > 0 => {
                anyhow::bail!("{e}; pass --allow-truncated to check the intact part")
            }
            Err(e) => return Err(e.into()),
        };
        let note = damage_note(&name, rrd.integrity());
        if rrd.integrity().checksum == Checksum::Absent {
            eprintln!(
                "note: {name} carries no ilirl checksum (written by rerun or an older ilirl): its framing, footer and messages were checked, but a changed value inside a data message would go unnoticed"
            );
        }
        if self.list {
            if let Some(note) = &note {
                eprintln!("warning: {note}");
            }
            // A reader that stops early (`| head`, `| grep -q`) closes the pipe: `main` ends
            // with success on that error.
            for p in rrd.paths() {
                outln!("{p}")?;
            }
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
        if let Some(note) = &note {
            outln!("{note}\n")?;
        }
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
        if note.is_some() {
            outln!(
                "(of the intact part: {} of {} bytes)",
                rrd.integrity().read_bytes,
                rrd.integrity().file_bytes
            )?;
        }
        Ok(if failed == 0 {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        })
    }
}
