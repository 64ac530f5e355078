//! The `serve` binary behind TLS and a token file, and the `sim` client of
//! it: SIGHUP re-reads the tokens (a failed read keeps the old ones), no
//! token reaches the log, `sim --server https://… --server-ca … --token-file`
//! plays the in-process run, and bad flags are errors naming the flag.

use service_common::secure::{write, Pki};
use service_common::FIGURE2;
use std::io::BufRead;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod service_common;

/// A running `marcopolo serve` on a free port, with its log lines.
struct Server {
    child: std::process::Child,
    addr: String,
    log: Arc<Mutex<Vec<String>>>,
    drain: Option<std::thread::JoinHandle<()>>,
}

impl Server {
    fn spawn(args: &[&str]) -> Server {
        Server::spawn_at("127.0.0.1:0", args)
    }

    fn spawn_at(addr: &str, args: &[&str]) -> Server {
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

    fn signal(&self, name: &str) {
        let ok = std::process::Command::new("kill")
            .args([&format!("-{name}"), &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(ok.success(), "kill -{name}");
    }

    /// Waits (at most 20 s) for the `n`-th log line containing `text`.
    fn wait_for(&self, text: &str, n: usize) {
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
    fn stop(mut self) -> Vec<String> {
        self.signal("TERM");
        assert!(self.child.wait().unwrap().success(), "unclean exit");
        self.drain.take().unwrap().join().unwrap();
        self.log.lock().unwrap().clone()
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
fn marcopolo(args: &[&str]) -> (bool, String, String) {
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

/// The PEM files of a fresh [`Pki`] in `dir`.
struct Files {
    ca: String,
    cert: String,
    key: String,
}

fn files(dir: &Path) -> Files {
    let pki = Pki::new();
    let path = |name: &str, text: &str| write(dir, name, text).display().to_string();
    Files {
        ca: path("ca.pem", &pki.ca),
        cert: path("server.pem", &pki.server.cert),
        key: path("server.key", &pki.server.key),
    }
}

/// The code of one ComputeFields call to `addr` over TLS with `token`.
fn call_code(runtime: &tokio::runtime::Runtime, addr: &str, ca: &str, token: &str) -> tonic::Code {
    use marcopolo::service::{ClientTls, RemoteOptions};
    let options = RemoteOptions {
        servers: vec![format!("https://{addr}")],
        tls: Some(ClientTls {
            ca_pem: std::fs::read(ca).unwrap(),
            identity: None,
        }),
        token: Some(token.to_string()),
    };
    runtime.block_on(async {
        let channel = options
            .endpoint(&options.servers[0])
            .unwrap()
            .connect()
            .await
            .unwrap();
        let mut client = options.client(channel).unwrap();
        let request = marcopolo::service::proto::ComputeFieldsRequest {
            snapshot: Some(service_common::good()),
            gain: true,
            ..Default::default()
        };
        match client.compute_fields(request).await {
            Ok(_) => tonic::Code::Ok,
            Err(s) => s.code(),
        }
    })
}

#[test]
fn sighup_rereads_the_token_file_and_no_token_reaches_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let f = files(dir.path());
    let tokens = write(dir.path(), "tokens", "old-token-4242\n");
    let tokens_arg = tokens.display().to_string();
    let server = Server::spawn(&[
        "--tls-cert",
        &f.cert,
        "--tls-key",
        &f.key,
        "--auth-token-file",
        &tokens_arg,
    ]);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let code = |token: &str| call_code(&runtime, &server.addr, &f.ca, token);
    assert_eq!(code("old-token-4242"), tonic::Code::Ok);
    assert_eq!(code("new-token-9191"), tonic::Code::Unauthenticated);

    std::fs::write(&tokens, "# rotated\nnew-token-9191\n").unwrap();
    server.signal("HUP");
    server.wait_for("bearer tokens reloaded", 1);
    assert_eq!(code("old-token-4242"), tonic::Code::Unauthenticated);
    assert_eq!(code("new-token-9191"), tonic::Code::Ok);

    // A file left empty by mistake: the old set stays, and the log says so.
    std::fs::write(&tokens, "# nothing yet\n").unwrap();
    server.signal("HUP");
    server.wait_for("cannot reload the bearer tokens", 1);
    assert_eq!(code("new-token-9191"), tonic::Code::Ok);

    let log = server.stop();
    assert!(
        log.iter().any(|l| l.contains("tokens=1")),
        "the count is logged: {log:?}"
    );
    for secret in ["old-token", "new-token"] {
        assert!(
            log.iter().all(|l| !l.contains(secret)),
            "{secret} in the log: {log:?}"
        );
    }
}

#[test]
fn sim_over_tls_with_a_token_is_the_in_process_run() {
    let dir = tempfile::tempdir().unwrap();
    let f = files(dir.path());
    let tokens = write(dir.path(), "tokens", "fleet-token\n")
        .display()
        .to_string();
    let client_token = write(dir.path(), "client-token", "# ours\n\nfleet-token\n")
        .display()
        .to_string();
    let server = Server::spawn(&[
        "--tls-cert",
        &f.cert,
        "--tls-key",
        &f.key,
        "--auth-token-file",
        &tokens,
    ]);
    let url = format!("https://{}", server.addr);
    let summary = |extra: &[&str]| {
        let mut args = vec!["sim", FIGURE2, "--seed", "6", "--json"];
        args.extend_from_slice(extra);
        let (ok, stdout, stderr) = marcopolo(&args);
        assert!(ok, "{stderr}");
        let mut v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        for volatile in ["wall_s", "real_time_factor", "backend"] {
            v.as_object_mut().unwrap().remove(volatile);
        }
        v
    };
    let served = summary(&[
        "--server",
        &url,
        "--server-ca",
        &f.ca,
        "--token-file",
        &client_token,
    ]);
    let local = summary(&[]);
    assert_eq!(served, local);
    assert!(served["pursuits"].as_u64().unwrap() > 0);

    // Without the token: the server's refusal, by name.
    let (ok, _, stderr) = marcopolo(&["sim", FIGURE2, "--server", &url, "--server-ca", &f.ca]);
    assert!(!ok);
    assert!(stderr.contains("Unauthenticated"), "{stderr}");
    let log = server.stop();
    assert!(log.iter().any(|l| l.contains("ComputeFields")));
}

#[test]
fn bad_tls_and_token_flags_are_errors_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let f = files(dir.path());
    let empty = write(dir.path(), "empty", "# no token\n")
        .display()
        .to_string();
    let missing = dir.path().join("absent.pem").display().to_string();
    let not_pem = write(dir.path(), "not.pem", "hello\n")
        .display()
        .to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "sim",
                FIGURE2,
                "--server",
                "http://127.0.0.1:1",
                "--server-ca",
                &f.ca,
            ],
            "--server-ca",
        ),
        (
            vec!["sim", FIGURE2, "--server", "https://127.0.0.1:1"],
            "--server-ca",
        ),
        (vec!["sim", FIGURE2, "--server", "127.0.0.1:1"], "--server"),
        (
            vec!["sim", FIGURE2, "--server", "http://127.0.0.1:1,"],
            "--server",
        ),
        (
            vec![
                "sim",
                FIGURE2,
                "--server",
                "https://127.0.0.1:1",
                "--server-ca",
                &missing,
            ],
            "--server-ca",
        ),
        (
            vec![
                "sim",
                FIGURE2,
                "--server",
                "https://127.0.0.1:1",
                "--server-ca",
                &f.ca,
                "--client-cert",
                &f.cert,
            ],
            "--client-key",
        ),
        (
            vec![
                "batch",
                FIGURE2,
                "--runs",
                "1",
                "--out",
                "/dev/null",
                "--server",
                "http://127.0.0.1:1",
                "--token-file",
                &empty,
            ],
            "--token-file",
        ),
        (vec!["serve", "--tls-cert", &f.cert], "--tls-key"),
        (
            vec!["serve", "--tls-cert", &f.cert, "--tls-key", &not_pem],
            "--tls-key",
        ),
        (
            vec!["serve", "--auth-token-file", &empty],
            "--auth-token-file",
        ),
    ];
    for (args, flag) in cases {
        let (ok, _, stderr) = marcopolo(&args);
        assert!(!ok, "{args:?} succeeded");
        assert!(
            stderr.contains(flag),
            "{args:?}: {flag} not named in {stderr}"
        );
    }
}

#[test]
fn serving_beyond_loopback_without_tls_warns() {
    let server = Server::spawn_at("0.0.0.0:0", &[]);
    let log = server.stop();
    assert!(
        log.iter()
            .any(|l| l.contains("WARN") && l.contains("without TLS")),
        "{log:?}"
    );
    let quiet = Server::spawn(&[]).stop();
    assert!(
        quiet.iter().all(|l| !l.contains("without TLS")),
        "{quiet:?}"
    );
}
