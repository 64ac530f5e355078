//! The `marcopolo` binary: a thin edge over the library (see `cli`).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let serving = matches!(cli.command, cli::Command::Serve(_));
    // Logs go to stderr: warnings by default, and for `serve` also its
    // lifecycle and one line per request (id, method, milliseconds).
    // RUST_LOG (info, debug, …) overrides.
    let default_filter = if serving { "info" } else { "warn" };
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_filter)),
        )
        .init();
    if !serving {
        exit_quietly_on_closed_stdout();
    }
    match cli::run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// `marcopolo … | head` should stop like any Unix tool, not panic in
/// `println!`: restore the default SIGPIPE action, which Rust's runtime sets
/// to "ignore". Servers keep ignoring it (a vanished client is not fatal).
fn exit_quietly_on_closed_stdout() {
    #[cfg(unix)]
    // SAFETY: called once at start-up, before any thread exists; SIG_DFL is
    // a valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
