//! The `marcopolo` binary: a thin edge over the library (see `cli`).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    give_the_vulkan_loader_a_runtime_dir();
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

/// Vulkan's window-system layers print `error: XDG_RUNTIME_DIR is invalid or
/// not set` when the variable is missing (a container, a cron job, `sudo`),
/// although a compute-only backend needs no window system and then works:
/// a user would read a failure into it. Without the variable, point it at a
/// private directory of this user's under the temporary directory. Done
/// first thing, before any thread exists; set variables are left alone.
fn give_the_vulkan_loader_a_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: getuid has no preconditions.
        let uid = unsafe { libc::getuid() };
        let dir = std::env::temp_dir().join(format!("marcopolo-runtime-{uid}"));
        let made = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        let ours = std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid);
        if (made.is_ok() || dir.exists()) && ours {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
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
