//! The batch output file: its stamped summary lines, reading them back (for
//! `batch --resume` and `report`), appending one whole line per finished run,
//! the final sort into seed order, and the SIGTERM/SIGINT stop flag.
//!
//! Every line is one JSON object: a run's [`Summary`] plus two keys,
//! `scenario_hash` (see [`scenario_hash`]) and `marcopolo_version`. Lines
//! written before these keys existed lack them: an "unknown scenario".

use anyhow::{bail, Context};
use marcopolo::game::Summary;
use marcopolo::world::Scenario;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The version that stamps every line.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Which scenario and binary wrote a line.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Stamp {
    /// `fnv1a64:` and 16 hex digits.
    pub scenario_hash: String,
    /// `CARGO_PKG_VERSION` of the binary.
    pub version: String,
}

impl Stamp {
    /// This binary's stamp for a scenario.
    pub fn of(scenario: &Scenario) -> Stamp {
        Stamp {
            scenario_hash: scenario_hash(scenario),
            version: VERSION.to_string(),
        }
    }
}

impl std::fmt::Display for Stamp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "scenario {} (marcopolo {})",
            self.scenario_hash, self.version
        )
    }
}

/// A stamp or its absence, in words.
pub fn describe(stamp: &Option<Stamp>) -> String {
    match stamp {
        Some(s) => s.to_string(),
        None => "unknown scenario (no scenario_hash: written before batches were stamped)".into(),
    }
}

/// FNV-1a, 64 bits.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash of a validated scenario: FNV-1a 64 of its `Debug` text, with
/// `[game] seed` set to 0 first (every line names its own seed, so the base
/// seed of `--runs` does not change what a seed's run gives).
pub fn scenario_hash(scenario: &Scenario) -> String {
    let mut s = scenario.clone();
    s.game.seed = 0;
    format!("fnv1a64:{:016x}", fnv1a64(format!("{s:?}").as_bytes()))
}

#[derive(Serialize)]
struct Stamped<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    scenario_hash: &'a str,
    marcopolo_version: &'a str,
}

/// One summary line, newline included.
pub fn line(summary: &Summary, stamp: &Stamp) -> anyhow::Result<String> {
    let mut text = serde_json::to_string(&Stamped {
        summary,
        scenario_hash: &stamp.scenario_hash,
        marcopolo_version: &stamp.version,
    })?;
    text.push('\n');
    Ok(text)
}

/// A line read back.
pub struct Record {
    pub summary: Summary,
    pub stamp: Option<Stamp>,
    /// 1-based line number.
    pub line: usize,
}

/// Parses one line (without its newline).
fn parse(text: &[u8], line: usize) -> anyhow::Result<Record> {
    let value: serde_json::Value = serde_json::from_slice(text)?;
    let field = |key: &str| value.get(key).and_then(|v| v.as_str()).map(String::from);
    let stamp = match (field("scenario_hash"), field("marcopolo_version")) {
        (Some(scenario_hash), Some(version)) => Some(Stamp {
            scenario_hash,
            version,
        }),
        (None, None) => None,
        _ => bail!("scenario_hash and marcopolo_version come together"),
    };
    let summary: Summary = serde_json::from_value(value)?;
    Ok(Record {
        summary,
        stamp,
        line,
    })
}

/// What a batch file holds.
pub struct Contents {
    pub records: Vec<Record>,
    /// Bytes up to the end of the last whole line.
    pub good_len: u64,
    /// The last line's number, if it is torn (unparseable, or cut short of
    /// its newline and unparseable).
    pub torn: Option<usize>,
    /// Whether the last record is whole but lacks its newline.
    pub missing_newline: bool,
}

/// Reads a batch file. Only the last line may be torn (`tolerate_torn`:
/// reported in [`Contents::torn`]; otherwise an error like any bad line).
pub fn read(path: &Path, tolerate_torn: bool) -> anyhow::Result<Contents> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Contents {
        records: Vec::new(),
        good_len: 0,
        torn: None,
        missing_newline: false,
    };
    let mut pos = 0;
    let mut number = 0;
    while pos < bytes.len() {
        number += 1;
        let (end, next) = match bytes[pos..].iter().position(|&b| b == b'\n') {
            Some(k) => (pos + k, pos + k + 1),
            None => (bytes.len(), bytes.len()),
        };
        let complete = end < next;
        let last = next >= bytes.len();
        let text = &bytes[pos..end];
        pos = next;
        if text.iter().all(u8::is_ascii_whitespace) {
            if complete {
                out.good_len = next as u64;
            }
            continue;
        }
        match parse(text, number) {
            Ok(record) => {
                out.records.push(record);
                out.good_len = next as u64;
                out.missing_newline = !complete;
            }
            Err(_) if last && tolerate_torn => out.torn = Some(number),
            Err(e) => {
                let hint = if last {
                    " (a torn last line from an interrupted batch? `batch --resume` repairs it)"
                } else {
                    ""
                };
                return Err(e).with_context(|| {
                    format!("{}:{number}: not a run summary{hint}", path.display())
                });
            }
        }
    }
    Ok(out)
}

/// The output file, appended to one whole line at a time.
pub struct Appender {
    file: std::fs::File,
}

impl Appender {
    /// Creates (or empties) `path`.
    pub fn create(path: &Path) -> anyhow::Result<Appender> {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        Ok(Appender { file })
    }

    /// Opens `path` for appending, first cutting it to `len` bytes (a torn
    /// last line) and ending a last line that lacks its newline.
    pub fn resume(path: &Path, len: u64, add_newline: bool) -> anyhow::Result<Appender> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open {} to append", path.display()))?;
        if file.metadata()?.len() > len {
            file.set_len(len)
                .with_context(|| format!("cannot truncate {}", path.display()))?;
        }
        let mut a = Appender { file };
        if add_newline {
            a.append("\n")?;
        }
        Ok(a)
    }

    /// Writes one whole line with a single `write_all` and flushes it.
    pub fn append(&mut self, line: &str) -> anyhow::Result<()> {
        self.file.write_all(line.as_bytes())?;
        self.file.flush()?;
        Ok(())
    }
}

/// Rewrites a finished batch file with its lines in seed order (stable):
/// a sibling temporary file, synced, renamed over it. Leaves anything that
/// is not a regular file (`/dev/stdout`) as written.
pub fn sort_by_seed(path: &Path) -> anyhow::Result<()> {
    if !std::fs::metadata(path)?.is_file() {
        return Ok(());
    }
    let text = std::fs::read_to_string(path)?;
    let mut lines: Vec<(u64, &str)> = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let v: serde_json::Value = serde_json::from_str(l)
            .with_context(|| format!("{}:{}: not JSON", path.display(), i + 1))?;
        let seed = v["seed"].as_u64().unwrap_or(u64::MAX);
        lines.push((seed, l));
    }
    if lines.windows(2).all(|w| w[0].0 <= w[1].0) {
        return Ok(());
    }
    lines.sort_by_key(|&(seed, _)| seed);
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".sorting-{}", std::process::id()));
    let tmp: PathBuf = path.with_file_name(name);
    let mut body = String::with_capacity(text.len());
    for (_, l) in &lines {
        body.push_str(l);
        body.push('\n');
    }
    let result = (|| -> anyhow::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(body.as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("cannot rewrite {} in seed order", path.display()))
}

/// The stop flag: the number of the first SIGTERM or SIGINT received, 0
/// before any.
pub mod stop {
    use std::sync::atomic::{AtomicI32, Ordering};

    static SIGNAL: AtomicI32 = AtomicI32::new(0);

    #[cfg(unix)]
    extern "C" fn on_signal(sig: libc::c_int) {
        // Only an atomic store: async-signal-safe.
        SIGNAL.store(sig, Ordering::SeqCst);
    }

    /// Catches SIGTERM and SIGINT once each: the first sets the flag, and
    /// the disposition goes back to the default, so a second one kills.
    pub fn install() {
        #[cfg(unix)]
        // SAFETY: `on_signal` only stores to an atomic, which is
        // async-signal-safe; the sigaction struct is zeroed and then filled
        // with a valid handler, an empty mask and flags.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            action.sa_flags = libc::SA_RESETHAND | libc::SA_RESTART;
            libc::sigemptyset(&mut action.sa_mask);
            for sig in [libc::SIGTERM, libc::SIGINT] {
                libc::sigaction(sig, &action, std::ptr::null_mut());
            }
        }
    }

    /// The signal that asked to stop, if any.
    pub fn requested() -> Option<i32> {
        match SIGNAL.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s),
        }
    }

    /// The signal's name.
    pub fn name(sig: i32) -> &'static str {
        #[cfg(unix)]
        {
            if sig == libc::SIGTERM {
                return "SIGTERM";
            }
            if sig == libc::SIGINT {
                return "SIGINT";
            }
        }
        let _ = sig;
        "a signal"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x85944171f73967e8);
    }
}
