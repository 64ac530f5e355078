//! The replay viewer: one self-contained HTML file (no network, everything
//! inlined) that plays a game trace on a canvas, with a read-only test hook
//! `window.marcopolo.stateAt(t)`.
//!
//! The trace is checked line by line first, so a malformed trace is a clear
//! error naming the line, never a broken page. The page decodes the records
//! once and indexes the periodic `state` records by time, so 100k-record
//! traces stay smooth.

use crate::game::Record;
use std::path::Path;
use strum::VariantNames;

const TEMPLATE: &str = include_str!("replay.html");

/// Record types a trace may hold: the `type` values of [`Record`].
pub const RECORD_TYPES: &[&str] = Record::VARIANTS;

/// Why a trace cannot be viewed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ViewError {
    /// Unreadable file.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The trace file.
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A line that is not one JSON object (e.g. truncated).
    #[error("{path}:{line}: not a JSON record ({message})")]
    Json {
        /// The trace file.
        path: String,
        /// 1-based line.
        line: usize,
        /// Parser message.
        message: String,
    },
    /// A record whose `type` is missing or unknown.
    #[error("{path}:{line}: unknown record type {found}; expected one of {}", RECORD_TYPES.join(", "))]
    UnknownType {
        /// The trace file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What was there.
        found: String,
    },
    /// The first record is not the header.
    #[error("{path}:1: a trace must start with a header record, found {found}")]
    NoHeader {
        /// The trace file.
        path: String,
        /// What was there.
        found: String,
    },
    /// No records at all.
    #[error("{path}: the trace is empty")]
    Empty {
        /// The trace file.
        path: String,
    },
}

/// Counts of a checked trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceCounts {
    /// Lines read, the header and the summary included.
    pub records: usize,
    /// `state` records.
    pub states: usize,
}

/// Checks every line of a trace (`path` only names it in messages).
pub fn check_trace(text: &str, path: &str) -> Result<TraceCounts, ViewError> {
    let mut counts = TraceCounts {
        records: 0,
        states: 0,
    };
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let value: serde_json::Value = serde_json::from_str(line).map_err(|e| ViewError::Json {
            path: path.into(),
            line: i + 1,
            message: e.to_string(),
        })?;
        let kind = value.get("type").and_then(|t| t.as_str());
        match kind {
            Some(k) if RECORD_TYPES.contains(&k) => {
                if counts.records == 0 && k != "header" {
                    return Err(ViewError::NoHeader {
                        path: path.into(),
                        found: format!("{k:?}"),
                    });
                }
                counts.states += (k == "state") as usize;
            }
            Some(k) => {
                return Err(ViewError::UnknownType {
                    path: path.into(),
                    line: i + 1,
                    found: format!("{k:?}"),
                })
            }
            None => {
                return Err(ViewError::UnknownType {
                    path: path.into(),
                    line: i + 1,
                    found: "(none)".into(),
                })
            }
        }
        counts.records += 1;
    }
    if counts.records == 0 {
        return Err(ViewError::Empty { path: path.into() });
    }
    Ok(counts)
}

/// The replay page for a checked trace.
pub fn html(trace: &str) -> String {
    // One JSON array of the records; "</" is escaped so the data cannot close
    // the script element it sits in.
    let mut data = String::with_capacity(trace.len() + 16);
    data.push('[');
    let mut first = true;
    for line in trace.lines().filter(|l| !l.trim().is_empty()) {
        if !first {
            data.push(',');
        }
        first = false;
        data.push_str(line);
    }
    data.push(']');
    let data = data.replace("</", "<\\/");
    TEMPLATE
        .replace("/*KINDS_DATA*/[]", &kinds_table())
        .replace("/*TRACE_DATA*/[]", &data)
}

/// The sensor kinds as the page draws them — name, label, colour — from
/// the kind table, given beside the trace (whose records name kinds only).
fn kinds_table() -> String {
    let kinds: Vec<serde_json::Value> = (crate::world::SensorKind::ALL.iter())
        .map(|k| {
            let spec = k.spec();
            serde_json::json!({"name": spec.name, "label": spec.label, "colour": spec.colour})
        })
        .collect();
    serde_json::Value::from(kinds)
        .to_string()
        .replace("</", "<\\/")
}

/// Reads, checks and converts a trace file into a replay page at `out`.
pub fn write_replay(trace_path: &Path, out: &Path) -> Result<TraceCounts, ViewError> {
    let name = trace_path.display().to_string();
    let text = std::fs::read_to_string(trace_path).map_err(|source| ViewError::Read {
        path: name.clone(),
        source,
    })?;
    let counts = check_trace(&text, &name)?;
    std::fs::write(out, html(&text)).map_err(|source| ViewError::Read {
        path: out.display().to_string(),
        source,
    })?;
    Ok(counts)
}
