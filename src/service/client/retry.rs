//! The clients' retry policy, written once for both (Rust and Python) in the
//! gRPC service config `proto/marcopolo/v1/service_config.json`: which
//! calls may be sent again (the idempotent ones: every FieldService RPC,
//! RenderGame and health; never CreateGame, Step or CloseGame, which change
//! a game), how often, the backoff between tries and the codes that mean the
//! server was not there. grpcio reads the file as it is; this side reads
//! the same numbers from it.
//!
//! One rule the file cannot say: tonic reports a connection that broke
//! before or while a reply came as UNKNOWN, INTERNAL or CANCELLED with the
//! transport error as its source (grpcio calls that UNAVAILABLE), so such a
//! status made on this side is retried like UNAVAILABLE; the same codes sent
//! by a server are answers.

use std::sync::LazyLock;
use std::time::Duration;
use tonic::{Code, Status};

/// The service config both clients load.
pub const SERVICE_CONFIG: &str = include_str!("../../../proto/marcopolo/v1/service_config.json");

/// The retry policy of the idempotent calls.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RetryPolicy {
    /// Tries in all, the first included.
    pub(crate) max_attempts: usize,
    /// The wait before the second try.
    pub(crate) initial_backoff: Duration,
    /// The longest wait between tries.
    pub(crate) max_backoff: Duration,
    /// How much each wait grows.
    pub(crate) multiplier: f64,
    /// The codes that mean the server was not there.
    pub(crate) retryable: Vec<Code>,
}

/// The policy of [`SERVICE_CONFIG`]'s FieldService entry.
pub(crate) static POLICY: LazyLock<RetryPolicy> = LazyLock::new(|| {
    RetryPolicy::parse(SERVICE_CONFIG).expect("the bundled service config parses")
});

impl RetryPolicy {
    /// The FieldService's retry policy in service-config JSON `text`.
    pub(crate) fn parse(text: &str) -> Result<RetryPolicy, String> {
        let config: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let methods = config["methodConfig"].as_array().ok_or("no methodConfig")?;
        let names_field_service = |m: &&serde_json::Value| {
            (m["name"].as_array().into_iter().flatten())
                .any(|n| n["service"] == "marcopolo.v1.FieldService" && n.get("method").is_none())
        };
        let method = methods
            .iter()
            .find(names_field_service)
            .ok_or("no FieldService entry")?;
        let policy = &method["retryPolicy"];
        let seconds = |key: &str| -> Result<Duration, String> {
            let text = policy[key]
                .as_str()
                .ok_or(format!("retryPolicy.{key} missing"))?;
            let number = text
                .strip_suffix('s')
                .ok_or(format!("retryPolicy.{key}: {text}"))?;
            number
                .parse::<f64>()
                .map(Duration::from_secs_f64)
                .map_err(|e| format!("retryPolicy.{key}: {e}"))
        };
        let codes = policy["retryableStatusCodes"]
            .as_array()
            .ok_or("no retryableStatusCodes")?;
        let retryable = codes
            .iter()
            .map(|c| code_named(c.as_str().unwrap_or_default()))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(RetryPolicy {
            max_attempts: policy["maxAttempts"]
                .as_u64()
                .ok_or("retryPolicy.maxAttempts")? as usize,
            initial_backoff: seconds("initialBackoff")?,
            max_backoff: seconds("maxBackoff")?,
            multiplier: policy["backoffMultiplier"]
                .as_f64()
                .ok_or("retryPolicy.backoffMultiplier")?,
            retryable,
        })
    }

    /// The wait after a failed try that waited `last`.
    pub(crate) fn next_backoff(&self, last: Duration) -> Duration {
        last.mul_f64(self.multiplier).min(self.max_backoff)
    }

    /// Whether `status` says the server was not there rather than
    /// answering: a retryable code, or UNKNOWN / INTERNAL / CANCELLED that
    /// this side made from an error of its own (the module docs). tonic
    /// gives such a status the error as its source; a status the server
    /// sent is read from its trailers and has none. (This side sets no
    /// deadline of its own, whose expiry would also be a CANCELLED with a
    /// source.)
    pub(crate) fn server_went_away(&self, status: &Status) -> bool {
        match status.code() {
            code if self.retryable.contains(&code) => true,
            Code::Unknown | Code::Internal | Code::Cancelled => {
                std::error::Error::source(status).is_some()
            }
            _ => false,
        }
    }
}

fn code_named(name: &str) -> Result<Code, String> {
    let code = match name {
        "UNAVAILABLE" => Code::Unavailable,
        "UNKNOWN" => Code::Unknown,
        "INTERNAL" => Code::Internal,
        "CANCELLED" => Code::Cancelled,
        "DEADLINE_EXCEEDED" => Code::DeadlineExceeded,
        "RESOURCE_EXHAUSTED" => Code::ResourceExhausted,
        "ABORTED" => Code::Aborted,
        other => {
            return Err(format!(
                "retryableStatusCodes: {other:?} is not a code to retry"
            ))
        }
    };
    Ok(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_policy_reads() {
        let p = &*POLICY;
        assert_eq!(p.max_attempts, 5);
        assert_eq!(p.initial_backoff, Duration::from_millis(50));
        assert_eq!(p.retryable, vec![Code::Unavailable]);
        assert_eq!(
            p.next_backoff(Duration::from_millis(50)),
            Duration::from_millis(100)
        );
        assert_eq!(
            p.next_backoff(Duration::from_secs(2)),
            Duration::from_secs(2)
        );
    }

    #[test]
    fn the_calls_that_change_a_game_are_never_retried() {
        let config: serde_json::Value = serde_json::from_str(SERVICE_CONFIG).unwrap();
        let named: Vec<String> = (config["methodConfig"].as_array().unwrap().iter())
            .flat_map(|m| m["name"].as_array().unwrap().iter())
            .map(|n| {
                format!(
                    "{}/{}",
                    n["service"].as_str().unwrap(),
                    n["method"].as_str().unwrap_or("*")
                )
            })
            .collect();
        for never in ["CreateGame", "Step", "CloseGame"] {
            assert!(
                !named
                    .iter()
                    .any(|n| n.ends_with(never) || n == "marcopolo.v1.GameService/*"),
                "{never} in {named:?}"
            );
        }
    }

    #[test]
    fn only_absence_is_retried() {
        let p = &*POLICY;
        assert!(p.server_went_away(&Status::unavailable("gone")));
        assert!(!p.server_went_away(&Status::unknown("the server said so")));
        assert!(!p.server_went_away(&Status::invalid_argument("goal: missing")));
        assert!(!p.server_went_away(&Status::unauthenticated("no token")));
        // A status the server sent has no source.
        assert!(!p.server_went_away(&Status::cancelled("the server gave up")));
        assert!(!p.server_went_away(&Status::internal("the server failed")));
        // What tonic's decoder makes of a reply body that broke off.
        let broken = std::io::Error::new(std::io::ErrorKind::ConnectionReset, "reset by peer");
        assert!(p.server_went_away(&Status::from_error(Box::new(broken))));
    }
}
