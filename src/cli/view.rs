//! `marcopolo view`: a game trace as a self-contained HTML replay.

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `marcopolo view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A trace written by `sim --trace`.
    pub trace: PathBuf,
    /// The HTML file to write.
    #[arg(long, value_name = "FILE.html")]
    pub out: PathBuf,
}

pub fn run(args: ViewArgs) -> anyhow::Result<ExitCode> {
    let counts = marcopolo::view::write_replay(&args.trace, &args.out)?;
    eprintln!(
        "wrote {} ({} records, {} states)",
        args.out.display(),
        counts.records,
        counts.states
    );
    Ok(ExitCode::SUCCESS)
}
