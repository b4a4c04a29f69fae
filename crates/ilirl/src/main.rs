use std::io::Write as _;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // SIGINT, SIGTERM, SIGHUP: remove our partial output files, exit 130, 143, 129.
    if let Err(e) = ilirl_io::atomic::clean_up_on_signals() {
        eprintln!("warning: partial files will be left on SIGINT/SIGTERM: {e}");
    }
    let cli = ilirl::cli::Cli::parse();
    let result = cli.run().and_then(|code| {
        std::io::stdout()
            .flush()
            .map_err(|e| anyhow::Error::new(e).context("writing to standard output"))?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        // `ilirl paper | head`: the reader of our stdout went away. That is its choice, not our
        // failure: no message, and success.
        Err(e) if closed_stdout(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Whether `e` comes from writing to a pipe whose reader has gone.
fn closed_stdout(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
