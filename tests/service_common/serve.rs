//! The `marcopolo serve` binary as a child process on a free port, with
//! its log lines, and `marcopolo ARGS` run to completion.

use std::io::BufRead;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A running `marcopolo serve` on a free port, with its log lines.
pub struct Server {
    pub child: std::process::Child,
    pub addr: String,
    log: Arc<Mutex<Vec<String>>>,
    drain: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    pub fn spawn(args: &[&str]) -> Server {
        Server::spawn_at("127.0.0.1:0", args)
    }

    pub fn spawn_at(addr: &str, args: &[&str]) -> Server {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
            .args(["serve", "--addr", addr])
            .args(args)
            .env("RUST_LOG", "info")
            .env("NO_COLOR", "1")
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut lines = std::io::BufReader::new(child.stderr.take().unwrap()).lines();
        let mut early = Vec::new();
        let addr = loop {
            let line = lines
                .next()
                .unwrap_or_else(|| panic!("the server exited: {early:?}"))
                .unwrap();
            if let Some(a) = line.strip_prefix("listening on ") {
                break a.to_string();
            }
            early.push(line);
        };
        let log = Arc::new(Mutex::new(early));
        let sink = log.clone();
        let drain = std::thread::spawn(move || {
            for line in lines.map_while(Result::ok) {
                sink.lock().unwrap().push(line);
            }
        });
        Server {
            child,
            addr,
            log,
            drain: Some(drain),
        }
    }

    pub fn signal(&self, name: &str) {
        let ok = std::process::Command::new("kill")
            .args([&format!("-{name}"), &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success(), "kill -{name}");
    }

    /// Waits (at most 20 s) for the `n`-th log line containing `text`.
    pub fn wait_for(&self, text: &str, n: usize) {
        let started = Instant::now();
        loop {
            let seen = self
                .log
                .lock()
                .unwrap()
                .iter()
                .filter(|l| l.contains(text))
                .count();
            if seen >= n {
                return;
            }
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "no {text:?} in the log: {:?}",
                self.log.lock().unwrap()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGTERM, a clean exit, and every log line.
    pub fn stop(mut self) -> Vec<String> {
        self.signal("TERM");
        assert!(self.child.wait().unwrap().success(), "unclean exit");
        self.drain.take().unwrap().join().unwrap();
        self.log.lock().unwrap().clone()
    }
}

impl Server {
    /// SIGKILL: gone at once, its connections cut mid-call.
    pub fn kill(mut self) {
        self.signal("KILL");
        let status = self.child.wait().unwrap();
        assert!(!status.success(), "it exited by itself: {status}");
        self.drain.take().unwrap().join().unwrap();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if self.drain.is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// `marcopolo ARGS`: success, stdout and stderr.
pub fn marcopolo(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
