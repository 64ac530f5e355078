//! The `serve` binary behind TLS and a token file, and the `sim` client of
//! it: SIGHUP re-reads the tokens (a failed read keeps the old ones; with
//! no token file it is logged and the server goes on), no token reaches
//! the log, and `sim --server https://… --server-ca … --token-file` plays
//! the in-process run. Bad flags are `service_tls_flags.rs`.

use service_common::secure::{files, write};
use service_common::serve::{marcopolo, Server};
use service_common::FIGURE2;

mod service_common;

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
fn sighup_without_a_token_file_is_logged_and_the_server_goes_on() {
    let server = Server::spawn(&[]);
    server.signal("HUP");
    server.wait_for("nothing to reload", 1);
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let serving = runtime.block_on(async {
        let channel = tonic::transport::Channel::from_shared(format!("http://{}", server.addr))
            .unwrap()
            .connect()
            .await
            .expect("still listening after SIGHUP");
        tonic_health::pb::health_client::HealthClient::new(channel)
            .check(tonic_health::pb::HealthCheckRequest {
                service: "marcopolo.v1.FieldService".into(),
            })
            .await
            .expect("still answering after SIGHUP")
            .into_inner()
            .status()
    });
    assert_eq!(
        serving,
        tonic_health::pb::health_check_response::ServingStatus::Serving
    );
    // And SIGTERM still stops it cleanly (`stop` asserts the exit).
    server.stop();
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
