//! The service behind TLS, mutual TLS and bearer tokens, in this process
//! with certificates made by the test: the right CA works, plaintext and a
//! wrong CA are refused, a client certificate is required when asked for
//! (each refusal with its reason);
//! without a valid token every call but health's is UNAUTHENTICATED, and
//! counted so. `service_tls_cli.rs` drives the `serve` binary.

use marcopolo::plan::PlanError;
use marcopolo::service::proto::ComputeFieldsRequest;
use marcopolo::service::{
    Client, ClientTls, RemoteOptions, RemotePlanner, Security, ServerTls, ServiceConfig, Tokens,
};
use service_common::good;
use service_common::secure::{sample, scrape, start_secured, tls_refusal, write, Pem, Pki};
use tonic::Code;

mod service_common;

fn server_tls(pki: &Pki, client_ca: Option<&str>) -> ServerTls {
    ServerTls {
        cert_pem: pki.server.cert.clone().into(),
        key_pem: pki.server.key.clone().into(),
        client_ca_pem: client_ca.map(|c| c.as_bytes().to_vec()),
    }
}

fn client_tls(ca: &str, identity: Option<&Pem>) -> ClientTls {
    ClientTls {
        ca_pem: ca.as_bytes().to_vec(),
        identity: identity.map(|p| (p.cert.clone().into(), p.key.clone().into())),
    }
}

/// Fields only: a small request every test can afford.
fn small_request() -> ComputeFieldsRequest {
    ComputeFieldsRequest {
        snapshot: Some(good()),
        gain: true,
        ..Default::default()
    }
}

/// A client of `options`' first server, or the connection's error.
async fn client(options: &RemoteOptions) -> Result<Client, String> {
    let endpoint = options
        .endpoint(&options.servers[0])
        .map_err(|e| e.to_string())?;
    let channel = endpoint.connect().await.map_err(|e| error_chain(&e))?;
    Ok(options.client(channel).unwrap())
}

fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text = format!("{text}: {s}");
        source = s.source();
    }
    text
}

/// The code of one small ComputeFields call through `options`, connection
/// failures included (as UNAVAILABLE, with the reason).
async fn call(options: &RemoteOptions) -> Result<(), (Code, String)> {
    let mut c = client(options).await.map_err(|e| (Code::Unavailable, e))?;
    c.compute_fields(small_request())
        .await
        .map(|_| ())
        .map_err(|s| (s.code(), error_chain(&s)))
}

fn https(server: &service_common::secure::SecureServer, tls: ClientTls) -> RemoteOptions {
    RemoteOptions {
        servers: vec![format!("https://127.0.0.1:{}", server.addr.port())],
        tls: Some(tls),
        token: None,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tls_works_with_the_right_ca_and_refuses_plaintext_and_a_wrong_ca() {
    let pki = Pki::new();
    let security = Security {
        tls: Some(server_tls(&pki, None)),
        tokens: None,
    };
    let server = start_secured(ServiceConfig::default(), security).await;
    let right = https(&server, client_tls(&pki.ca, None));
    call(&right).await.expect("a TLS call with the right CA");

    // The server answers plaintext with a TLS alert and closes. What
    // tonic makes of that races with the close (the alert read as an
    // HTTP/2 frame of absurd size, a closed connection, a broken pipe),
    // but it is always the connection failing, never the service.
    let plaintext = RemoteOptions::plain(&format!("http://{}", server.addr));
    let (code, message) = call(&plaintext)
        .await
        .expect_err("a plaintext client got an answer from a TLS server");
    assert!(
        message.contains("transport error"),
        "not a connection failure: {code:?} {message}"
    );
    // Without the race: the preface alone, in one write, gets the alert.
    let addr = server.addr;
    let reply = tokio::task::spawn_blocking(move || {
        use std::io::{Read, Write};
        let mut tcp = std::net::TcpStream::connect(addr).unwrap();
        tcp.write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n").unwrap();
        let mut reply = Vec::new();
        let _ = tcp.read_to_end(&mut reply);
        reply
    })
    .await
    .unwrap();
    assert_eq!(
        reply.first(),
        Some(&0x15),
        "not a TLS alert record: {reply:?}"
    );

    let wrong = https(&server, client_tls(&pki.other_ca, None));
    let (code, message) = call(&wrong).await.expect_err("a wrong CA was trusted");
    assert_eq!(code, Code::Unavailable);
    assert!(
        message.contains("invalid peer certificate") && message.contains("UnknownIssuer"),
        "the handshake error does not say why: {message}"
    );
    // The planner's error names the server and the reason too (it blocks:
    // off the runtime's threads).
    let options = wrong.clone();
    let connected = tokio::task::spawn_blocking(move || RemotePlanner::connect_to(&options).err())
        .await
        .unwrap();
    match connected {
        Some(PlanError::Remote {
            server: s, message, ..
        }) => {
            assert_eq!(s, wrong.servers[0]);
            assert!(message.contains("invalid peer certificate"), "{message}");
        }
        Some(other) => panic!("expected a remote error, got {other}"),
        None => panic!("connected through a wrong CA"),
    }
    // Refused handshakes leave the server serving.
    call(&right).await.expect("the server still serves");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mutual_tls_requires_a_certificate_from_the_client_ca() {
    let pki = Pki::new();
    let security = Security {
        tls: Some(server_tls(&pki, Some(&pki.client_ca))),
        tokens: None,
    };
    let server = start_secured(ServiceConfig::default(), security).await;
    // In TLS 1.3 the client's handshake is done before the server has
    // judged its certificate: tonic sees the connection closed, and the
    // server's reason is the alert it sent, which a bare client reads.
    for (who, identity, alert) in [
        ("no certificate", None, "CertificateRequired"),
        ("another CA's certificate", Some(&pki.stranger), "UnknownCA"),
    ] {
        let options = https(&server, client_tls(&pki.ca, identity));
        assert!(
            call(&options).await.is_err(),
            "a client with {who} got an answer"
        );
        let (addr, ca, identity) = (server.addr, pki.ca.clone(), identity.cloned());
        let reason = tokio::task::spawn_blocking(move || tls_refusal(addr, &ca, identity.as_ref()))
            .await
            .unwrap();
        assert_eq!(reason, format!("received fatal alert: {alert}"), "{who}");
    }
    let known = https(&server, client_tls(&pki.ca, Some(&pki.client)));
    call(&known)
        .await
        .expect("a client certificate from the client CA");
    server.stop().await;
}

/// The reflection service's list of services, asked without or with `token`.
async fn list_services(
    addr: std::net::SocketAddr,
    token: Option<&str>,
) -> Result<Vec<String>, Code> {
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    let channel = tonic::transport::Channel::from_shared(format!("http://{addr}"))
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut client = ServerReflectionClient::new(channel);
    let mut request = tonic::Request::new(tokio_stream::iter(vec![ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    }]));
    if let Some(t) = token {
        request
            .metadata_mut()
            .insert("authorization", format!("Bearer {t}").parse().unwrap());
    }
    let mut replies = client
        .server_reflection_info(request)
        .await
        .map_err(|s| s.code())?
        .into_inner();
    match replies.message().await.map_err(|s| s.code())? {
        Some(reply) => match reply.message_response {
            Some(MessageResponse::ListServicesResponse(list)) => {
                Ok(list.service.into_iter().map(|s| s.name).collect())
            }
            other => panic!("unexpected reflection reply {other:?}"),
        },
        None => panic!("no reflection reply"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_valid_token_every_call_but_health_is_unauthenticated_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "tokens",
        "# two clients\nalpha-token\n\nbeta-token\n",
    );
    let security = Security {
        tls: None,
        tokens: Some(Tokens::from_file(&file).unwrap()),
    };
    let server = start_secured(ServiceConfig::default(), security).await;
    let url = format!("http://{}", server.addr);
    let with = |token: Option<&str>| RemoteOptions {
        token: token.map(str::to_string),
        ..RemoteOptions::plain(&url)
    };
    for (token, expected) in [
        (None, Err(Code::Unauthenticated)),
        (Some("wrong-token"), Err(Code::Unauthenticated)),
        (Some("alpha-tok"), Err(Code::Unauthenticated)),
        (Some("alpha-token"), Ok(())),
        (Some("beta-token"), Ok(())),
    ] {
        let got = call(&with(token)).await.map_err(|(code, _)| code);
        assert_eq!(got, expected, "token {token:?}");
    }

    // The scheme's name in any case; anything but Bearer refused.
    for (value, expected) in [
        ("bearer alpha-token", Code::Ok),
        ("BEARER  beta-token", Code::Ok),
        ("Basic alpha-token", Code::Unauthenticated),
        ("alpha-token", Code::Unauthenticated),
    ] {
        let channel = tonic::transport::Channel::from_shared(url.clone())
            .unwrap()
            .connect()
            .await
            .unwrap();
        let mut raw =
            marcopolo::service::proto::field_service_client::FieldServiceClient::new(channel);
        let mut request = tonic::Request::new(small_request());
        request
            .metadata_mut()
            .insert("authorization", value.parse().unwrap());
        let got = raw
            .compute_fields(request)
            .await
            .map(|_| Code::Ok)
            .unwrap_or_else(|s| s.code());
        assert_eq!(got, expected, "{value:?}");
    }

    // Health stays open, so probes and load balancers need no token.
    let channel = tonic::transport::Channel::from_shared(url.clone())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let reply = health
        .check(tonic_health::pb::HealthCheckRequest {
            service: "marcopolo.v1.FieldService".into(),
        })
        .await
        .expect("health answers without a token")
        .into_inner();
    assert_eq!(
        reply.status(),
        tonic_health::pb::health_check_response::ServingStatus::Serving
    );

    // Reflection follows the RPCs' rule.
    assert_eq!(
        list_services(server.addr, None).await,
        Err(Code::Unauthenticated)
    );
    let listed = list_services(server.addr, Some("beta-token"))
        .await
        .unwrap();
    assert!(listed.iter().any(|s| s == "marcopolo.v1.FieldService"));

    let text = scrape(server.metrics_addr);
    let count = |code: &str| {
        sample(
            &text,
            &format!(r#"marcopolo_requests_total{{code="{code}",method="ComputeFields"}}"#),
        )
    };
    assert_eq!(count("UNAUTHENTICATED"), Some(5.0), "{text}");
    assert_eq!(count("OK"), Some(4.0), "{text}");
    server.stop().await;
}
