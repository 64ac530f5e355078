//! An error and its causes in one line: what the server's start-up errors
//! and the client's reports of a failed call share.

/// An error and its causes, `a: b: c` (tonic's transport errors say
/// little at the top).
pub(crate) fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    with_causes(e.to_string(), e.source())
}

/// `text`, then each reason in the chain from `source` that it does not
/// already say (hyper repeats some reasons one level down): what
/// `error_chain` and the client's report of a failed call share.
pub(crate) fn with_causes(
    mut text: String,
    mut source: Option<&(dyn std::error::Error + 'static)>,
) -> String {
    while let Some(s) = source {
        let reason = s.to_string();
        if !text.contains(&reason) {
            text.push_str(": ");
            text.push_str(&reason);
        }
        source = s.source();
    }
    text
}
