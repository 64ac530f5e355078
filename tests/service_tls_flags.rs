//! Bad TLS and token flags of `serve`, `sim` and `batch`: errors naming
//! the flag, never a panic or a flag ignored; TLS files that parse but do
//! not fit are found before `serve` says it listens; a token sent in
//! plaintext beyond loopback is warned about.

use service_common::secure::{files, write};
use service_common::serve::marcopolo;
use service_common::FIGURE2;

mod service_common;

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
        // Client TLS without a server to use it on: refused, not ignored.
        (
            vec![
                "sim",
                FIGURE2,
                "--client-cert",
                &f.cert,
                "--client-key",
                &f.key,
            ],
            "--server",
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

/// `serve` on a free port with these TLS flags: it must fail, and its
/// stderr.
fn serve_fails(tls: &[&str]) -> String {
    let mut args = vec!["serve", "--addr", "127.0.0.1:0"];
    args.extend_from_slice(tls);
    let (ok, _, stderr) = marcopolo(&args);
    assert!(!ok, "{args:?} served");
    stderr
}

#[test]
fn tls_files_that_do_not_fit_fail_before_listening_and_name_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let f = files(dir.path());
    // PEM, but not what the flag needs.
    let cases = [
        (
            vec!["--tls-cert", &f.cert, "--tls-key", &f.other_key],
            "--tls-key",
            "does not fit the certificate",
        ),
        (
            vec!["--tls-cert", &f.key, "--tls-key", &f.key],
            "--tls-cert",
            "no CERTIFICATE",
        ),
        (
            vec!["--tls-cert", &f.cert, "--tls-key", &f.cert],
            "--tls-key",
            "the private key",
        ),
        (
            vec![
                "--tls-cert",
                &f.cert,
                "--tls-key",
                &f.key,
                "--tls-client-ca",
                &f.key,
            ],
            "--tls-client-ca",
            "no CERTIFICATE",
        ),
    ];
    for (tls, flag, reason) in cases {
        let stderr = serve_fails(&tls);
        assert!(
            stderr.contains(flag) && stderr.contains(reason),
            "{tls:?}: {flag} / {reason:?} not in {stderr}"
        );
        // A script waiting for the address never sees the server ready.
        assert!(!stderr.contains("listening on"), "{tls:?}: {stderr}");
    }
}

#[test]
fn a_token_for_a_plaintext_server_beyond_loopback_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let token = write(dir.path(), "token", "t0ken\n").display().to_string();
    let warning = "--token-file with a plaintext http:// server beyond loopback";
    // TEST-NET-1 (RFC 5737): nothing answers; the run fails after the
    // warning, which is all this looks at.
    for (server, warned) in [
        ("http://192.0.2.1:1", true),
        ("http://127.0.0.1:1", false),
        ("http://localhost:1", false),
        ("http://[::1]:1", false),
    ] {
        let (ok, _, stderr) =
            marcopolo(&["sim", FIGURE2, "--server", server, "--token-file", &token]);
        assert!(!ok, "{server}: nothing listens there");
        assert_eq!(stderr.contains(warning), warned, "{server}: {stderr}");
        assert!(!stderr.contains("t0ken"), "the token in the log: {stderr}");
    }
}
