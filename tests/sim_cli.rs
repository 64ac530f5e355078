//! `sim`, `batch` and `report` from the command line.

use cli_common::{marcopolo, marcopolo_ok};

mod cli_common;

fn figure2() -> String {
    format!("{}/scenarios/figure2.toml", env!("CARGO_MANIFEST_DIR"))
}

/// figure2 cut to 300 s, for speed.
fn short_scenario(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string(figure2())
        .unwrap()
        .replace("duration = 1200.0", "duration = 300.0");
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn sim_json_has_the_promised_keys() {
    let out = marcopolo_ok(&["sim", &figure2(), "--seed", "2", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "seed",
        "targets_entered",
        "targets_captured",
        "targets_escaped",
        "detections",
        "investigations",
        "pursuits",
        "mean_capture_time",
        "sim_time",
        "steps",
        "real_time_factor",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["seed"], 2);
    assert_eq!(v["sim_time"], 1200.0);
    assert_eq!(v["steps"], 2400);
    assert!(v["mean_capture_time"].is_null() || v["mean_capture_time"].as_f64().unwrap() > 0.0);
}

#[test]
fn sim_writes_trace_and_pictures() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let trace = dir.path().join("t.jsonl");
    let svg = dir.path().join("f.svg");
    let png = dir.path().join("f.png");
    marcopolo_ok(&[
        "sim",
        &scenario,
        "--trace",
        trace.to_str().unwrap(),
        "--render",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&trace).unwrap();
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(
        (first["type"].as_str(), last["type"].as_str()),
        (Some("header"), Some("summary"))
    );
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(
        picture.starts_with("<svg")
            && picture.contains(r#"fill="black""#)
            && picture.contains("purple")
    );
    marcopolo_ok(&[
        "sim",
        &scenario,
        "--render",
        png.to_str().unwrap(),
        "--render-field",
        "gain",
    ]);
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 1000);
}

#[test]
fn sim_rejects_a_picture_it_cannot_draw_before_running() {
    let out = marcopolo(&["sim", &figure2(), "--render", "/tmp/picture.gif"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must be .svg or .png"));
}

#[test]
fn shards_concatenate_to_the_whole_batch_and_report_summarises() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let all = path("all.jsonl");
    marcopolo_ok(&[
        "batch", &scenario, "--seeds", "10..16", "--jobs", "2", "--out", &all,
    ]);
    let mut shards = Vec::new();
    for i in 0..3 {
        let file = path(&format!("shard{i}.jsonl"));
        let out = marcopolo(&[
            "batch",
            &scenario,
            "--seeds",
            "10..16",
            "--shard",
            &format!("{i}/3"),
            "--out",
            &file,
        ]);
        assert!(out.status.success());
        shards.extend(
            std::fs::read_to_string(&file)
                .unwrap()
                .lines()
                .map(String::from),
        );
    }
    let mut whole: Vec<String> = std::fs::read_to_string(&all)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(whole.len(), 6);
    whole.sort();
    shards.sort();
    assert_eq!(whole, shards, "shards are not a partition of the batch");
    let figure = path("report.png");
    let out = marcopolo_ok(&["report", &all, "--png", &figure]);
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("6 runs") && table.contains("| capture rate | 6 |") && table.contains("95%"),
        "{table}"
    );
    assert!(std::fs::read(&figure).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn batch_and_report_reject_bad_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out_file = dir.path().join("x.jsonl");
    let out = marcopolo(&[
        "batch",
        &figure2(),
        "--seeds",
        "5..5",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("empty seed range"));
    let out = marcopolo(&[
        "batch",
        &figure2(),
        "--runs",
        "2",
        "--shard",
        "3/3",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 <= I < N"));
    let bad = dir.path().join("bad.jsonl");
    std::fs::write(&bad, "{\"seed\": 1}\n").unwrap();
    let out = marcopolo(&["report", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.jsonl:1") && err.contains("not a run summary"),
        "{err}"
    );
}
