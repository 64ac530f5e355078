//! The replay viewer: the page shows the trace (checked in a real headless
//! Chromium through playwright-core when present), and malformed traces are
//! clear CLI errors naming the line.

use cli_common::{marcopolo, marcopolo_ok};
use std::path::{Path, PathBuf};
use std::process::Command;

mod cli_common;

fn seeded_trace(dir: &Path) -> PathBuf {
    seeded_trace_with(dir, &[])
}

/// The seeded 600 s game's trace, `sim` given `extra` flags too.
fn seeded_trace_with(dir: &Path, extra: &[&str]) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/figure2.toml"
    ))
    .unwrap()
    .replace("duration = 1200.0", "duration = 600.0");
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, text).unwrap();
    let trace = dir.join("trace.jsonl");
    marcopolo_ok(
        &[
            "sim",
            scenario.to_str().unwrap(),
            "--seed",
            "4",
            "--trace",
            trace.to_str().unwrap(),
        ]
        .into_iter()
        .chain(extra.iter().copied())
        .collect::<Vec<_>>(),
    );
    trace
}

fn records(trace: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// What the page must show at three state-record times, straight from the trace.
fn expectations(recs: &[serde_json::Value]) -> serde_json::Value {
    let states: Vec<&serde_json::Value> = recs.iter().filter(|r| r["type"] == "state").collect();
    let picks = [
        states[3],
        states[states.len() / 2],
        states[states.len() - 2],
    ];
    let detections: Vec<f64> = recs
        .iter()
        .filter(|r| r["type"] == "detection")
        .map(|r| r["t"].as_f64().unwrap())
        .collect();
    let times: Vec<serde_json::Value> = picks
        .iter()
        .map(|s| {
            let t = s["t"].as_f64().unwrap();
            let agents = |key: &str, kind: &str| -> Vec<serde_json::Value> {
                s[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|a| {
                        serde_json::json!({
                            "kind": kind, "id": a["id"], "x": a["position"][0], "y": a["position"][1], "mode": a["mode"],
                        })
                    })
                    .collect()
            };
            serde_json::json!({
                "t": t,
                "sensors": agents("sensors", "sensor"),
                "targets": agents("targets", "target"),
                "detections": detections.iter().filter(|&&d| d <= t + 1e-9).count(),
            })
        })
        .collect();
    // C-targets: the targets whose latest detection left them partially
    // observed, with two detections for a line, not captured yet; checked at
    // the picks and when the first such cone appears.
    let cones_at = |t: f64| -> Vec<u64> {
        let mut latest: std::collections::BTreeMap<u64, (usize, bool)> = Default::default();
        let mut caught = std::collections::BTreeSet::new();
        for r in recs
            .iter()
            .filter(|r| r["t"].as_f64().is_some_and(|x| x <= t))
        {
            let target = r["target"].as_u64().unwrap_or(u64::MAX);
            match r["type"].as_str() {
                Some("detection") => {
                    let e = latest.entry(target).or_default();
                    *e = (e.0 + 1, r["observation"] == "partial");
                }
                Some("capture") => {
                    caught.insert(target);
                }
                _ => {}
            }
        }
        latest
            .into_iter()
            .filter(|(id, (n, partial))| *n >= 2 && *partial && !caught.contains(id))
            .map(|(id, _)| id)
            .collect()
    };
    let mut cone_times: Vec<f64> = picks.iter().map(|s| s["t"].as_f64().unwrap()).collect();
    let first = recs
        .iter()
        .filter(|r| r["type"] == "detection")
        .map(|r| r["t"].as_f64().unwrap())
        .find(|&t| !cones_at(t).is_empty())
        .expect("the seeded game has a C-target");
    cone_times.push(first);
    let cones: Vec<serde_json::Value> = cone_times
        .into_iter()
        .map(|t| serde_json::json!({ "t": t, "targets": cones_at(t) }))
        .collect();
    // sim names the game after its scenario file's stem.
    assert_eq!(recs[0]["scenario"], "s", "{}", recs[0]);
    serde_json::json!({
        "scenario": recs[0]["scenario"],
        "sensors": recs[0]["sensors"].as_array().unwrap().len(),
        "times": times,
        "cones": cones,
        "heat": heat_expectations(recs),
    })
}

/// Two map refreshes whose gain fields differ, with their ranges (null
/// for a trace without fields: the page must say why it has no heat map).
fn heat_expectations(recs: &[serde_json::Value]) -> serde_json::Value {
    let fields: Vec<&serde_json::Value> = recs.iter().filter(|r| r["type"] == "fields").collect();
    let Some(first) = fields.first() else {
        return serde_json::Value::Null;
    };
    let other = fields
        .iter()
        .find(|f| f["gain"]["data"] != first["gain"]["data"])
        .expect("two map refreshes with different gain fields");
    let at = |f: &serde_json::Value| serde_json::json!({ "t": f["t"], "lo": f["gain"]["lo"], "hi": f["gain"]["hi"] });
    serde_json::json!([at(first), at(other)])
}

#[test]
fn the_page_is_self_contained_and_carries_the_trace() {
    let dir = tempfile::tempdir().unwrap();
    let trace = seeded_trace(dir.path());
    let html = dir.path().join("replay.html");
    marcopolo_ok(&[
        "view",
        trace.to_str().unwrap(),
        "--out",
        html.to_str().unwrap(),
    ]);
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("window.marcopolo") && page.contains("<canvas"));
    for remote in ["http://", "https://", "<link", "src=\""] {
        assert!(
            !page.contains(remote),
            "the page refers to something outside itself: {remote}"
        );
    }
    let n = records(&trace).len();
    assert!(page.contains(r#""type":"header""#) && page.matches(r#""type":"#).count() == n);
}

#[test]
fn sim_view_writes_the_same_page_as_view() {
    let dir = tempfile::tempdir().unwrap();
    let trace = seeded_trace(dir.path());
    let scenario = dir.path().join("s.toml");
    let (a, b) = (dir.path().join("a.html"), dir.path().join("b.html"));
    marcopolo_ok(&[
        "sim",
        scenario.to_str().unwrap(),
        "--seed",
        "4",
        "--view",
        a.to_str().unwrap(),
    ]);
    assert!(marcopolo(&[
        "view",
        trace.to_str().unwrap(),
        "--out",
        b.to_str().unwrap()
    ])
    .status
    .success());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

#[test]
fn malformed_traces_are_errors_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let trace = seeded_trace(dir.path());
    let text = std::fs::read_to_string(&trace).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let out_html = dir.path().join("x.html");
    let cases = [
        (
            "truncated.jsonl",
            format!(
                "{}\n{}",
                lines[..5].join("\n"),
                &lines[5][..lines[5].len() / 2]
            ),
            "truncated.jsonl:6: not a JSON record",
        ),
        (
            "unknown.jsonl",
            format!(
                "{}\n{{\"type\":\"teleport\",\"t\":1.0}}\n",
                lines[..3].join("\n")
            ),
            "unknown.jsonl:4: unknown record type \"teleport\"",
        ),
        (
            "headless.jsonl",
            lines[1..].join("\n"),
            "headless.jsonl:1: a trace must start with a header",
        ),
        (
            "empty.jsonl",
            String::new(),
            "empty.jsonl: the trace is empty",
        ),
    ];
    for (name, content, message) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, content).unwrap();
        let out = marcopolo(&[
            "view",
            path.to_str().unwrap(),
            "--out",
            out_html.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{name}: {err}");
        assert!(!err.contains("panicked"));
    }
    assert!(!out_html.exists(), "a broken page was written");
}

/// Node, playwright-core (tests/browser) and Chromium, or why not.
fn browser() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser");
    if !root.join("node_modules/playwright-core").exists() {
        return Err("playwright-core is not installed (cd tests/browser && npm ci)".into());
    }
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if !Path::new(&chromium).exists() {
        return Err(format!("{chromium} is missing (apt-get install chromium)"));
    }
    Command::new("node")
        .arg("--version")
        .output()
        .map_err(|e| format!("node: {e}"))?;
    Ok(())
}

#[test]
fn a_real_browser_shows_the_trace_plays_and_draws() {
    in_a_browser(&[]);
}

#[test]
fn a_real_browser_shows_the_heat_map_in_force_at_each_refresh() {
    in_a_browser(&["--trace-fields"]);
}

/// The page of the seeded game's trace (`sim` given `extra`) checked in
/// Chromium by `tests/browser/replay.test.mjs`, or a skip saying why not.
fn in_a_browser(extra: &[&str]) {
    if let Err(why) = browser() {
        if std::env::var("MARCOPOLO_REQUIRE_BROWSER").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_BROWSER=1 but {why}");
        }
        eprintln!("SKIPPED: {why}; set MARCOPOLO_REQUIRE_BROWSER=1 to make this a failure");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let trace = seeded_trace_with(dir.path(), extra);
    let html = dir.path().join("replay.html");
    assert!(marcopolo(&[
        "view",
        trace.to_str().unwrap(),
        "--out",
        html.to_str().unwrap()
    ])
    .status
    .success());
    let expected = dir.path().join("expected.json");
    std::fs::write(&expected, expectations(&records(&trace)).to_string()).unwrap();
    let shot = dir.path().join("shot.png");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser/replay.test.mjs");
    let out = Command::new("node")
        .arg(&script)
        .args([&html, &expected, &shot])
        .output()
        .expect("node runs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "browser test failed:\n{log}");
    assert!(log.contains(" passed, 0 failed"), "{log}");
    assert!(std::fs::read(&shot).unwrap().starts_with(b"\x89PNG"));
    if let Ok(keep) = std::env::var("MARCOPOLO_KEEP_SCREENSHOT") {
        let keep = match extra.is_empty() {
            true => keep,
            false => keep.replace(".png", "-heat.png"),
        };
        std::fs::copy(&shot, keep).unwrap();
    }
}

#[test]
fn trace_fields_keep_the_bundled_game_small_and_the_rest_of_the_trace_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = cli_common::scenario_path("figure2.toml");
    let (plain, with) = (
        dir.path().join("plain.jsonl"),
        dir.path().join("with.jsonl"),
    );
    // Seed 5 changes its fields at the most map refreshes of seeds 1–10.
    for (path, extra) in [(&plain, None), (&with, Some("--trace-fields"))] {
        let mut args = vec![
            "sim",
            &scenario,
            "--seed",
            "5",
            "--trace",
            path.to_str().unwrap(),
        ];
        args.extend(extra);
        marcopolo_ok(&args);
    }
    let (plain, with) = (
        std::fs::read_to_string(&plain).unwrap(),
        std::fs::read_to_string(&with).unwrap(),
    );
    // docs/reference/sim.md states this limit for the bundled 1200 s game.
    const LIMIT: usize = 2 << 20;
    assert!(with.len() <= LIMIT, "{} bytes with fields", with.len());
    let fields: Vec<&str> = with
        .lines()
        .filter(|l| l.contains(r#""type":"fields""#))
        .collect();
    assert!(fields.len() >= 2, "{} fields records", fields.len());
    let rest: Vec<&str> = with
        .lines()
        .filter(|l| !l.contains(r#""type":"fields""#))
        .collect();
    assert_eq!(rest, plain.lines().collect::<Vec<_>>());
    let first: serde_json::Value = serde_json::from_str(fields[0]).unwrap();
    assert_eq!(first["encoding"], "u8-zlib-base64");
    assert_eq!(
        (
            first["nx"].as_u64(),
            first["ny"].as_u64(),
            first["step"].as_u64()
        ),
        (Some(100), Some(75), Some(1))
    );
    let out = marcopolo(&["sim", &scenario, "--trace-fields"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--trace-fields"));
    assert_eq!(out.status.code(), Some(2));
}
