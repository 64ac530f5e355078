//! The `marcopolo` binary end to end: JSON keys, NumPy outputs, and bad input
//! ending in a clear message and a non-zero exit, never a panic.

use cli_common::{marcopolo, marcopolo_ok, scenario_path};
use std::path::Path;
use std::process::{Command, Output};

mod cli_common;

/// Reads a .npy header: (descr, shape) and checks the data length.
fn npy_header(path: &Path) -> (String, Vec<usize>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "header not 64-byte aligned");
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    let descr = header
        .split("'descr': '")
        .nth(1)
        .unwrap()
        .split('\'')
        .next()
        .unwrap()
        .to_string();
    assert!(header.contains("'fortran_order': False"));
    let dims = header
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let shape: Vec<usize> = dims
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let item = if descr == "<f4" { 4 } else { 1 };
    assert_eq!(
        bytes.len() - 10 - len,
        shape.iter().product::<usize>() * item
    );
    (descr, shape)
}

#[test]
fn coverage_json_has_the_promised_keys() {
    let out = marcopolo_ok(&["coverage", &scenario_path("figure2.toml"), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["backend"], "cpu");
    assert_eq!(v["k"], 3);
    let p = v["p_track_k"].as_f64().unwrap();
    assert!(p > 0.0 && p < 1.0);
    let a = v["area_coverage"].as_f64().unwrap();
    assert!(a > 0.0 && a < 1.0);
    assert_eq!(v["grid"]["nx"], 100);
    assert_eq!(v["grid"]["ny"], 75);
    assert_eq!(v["grid"]["cell"], 2.0);
    assert_eq!(v["sensors"].as_array().unwrap().len(), 10);
    assert_eq!(v["tracks"][0]["partially_observed"], true);
}

#[test]
fn human_summary_is_short_and_names_the_numbers() {
    let out = marcopolo(&["coverage", &scenario_path("figure2.toml")]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("P_S^3 = ") && text.contains("area coverage"),
        "{text}"
    );
    assert!(text.lines().count() < 20);
}

#[test]
fn fields_out_writes_numpy_arrays_of_the_documented_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("fields");
    marcopolo_ok(&[
        "coverage",
        &scenario_path("figure2.toml"),
        "--fields-out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(
        npy_header(&out_dir.join("gain.npy")),
        ("<f4".into(), vec![10, 75, 100])
    );
    assert_eq!(
        npy_header(&out_dir.join("free.npy")),
        ("|u1".into(), vec![2, 75, 100])
    );
    assert_eq!(
        npy_header(&out_dir.join("p_r.npy")),
        ("<f4".into(), vec![1, 10, 75, 100])
    );
    assert_eq!(
        npy_header(&out_dir.join("ctarget.npy")),
        ("|u1".into(), vec![1, 10, 75, 100])
    );
    assert_eq!(
        npy_header(&out_dir.join("observation.npy")),
        ("|u1".into(), vec![10, 75, 100])
    );
}

#[test]
fn bad_scenario_exits_nonzero_with_the_message_and_no_backtrace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let text = std::fs::read_to_string(scenario_path("figure2.toml"))
        .unwrap()
        .replacen("radius = 10.0", "radius = -1.0", 1);
    std::fs::write(&path, text).unwrap();
    let out = marcopolo(&["coverage", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("sensors[0].radius: must be greater than 0"),
        "{err}"
    );
    assert!(err.contains("bad.toml"), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

/// The line and 1-based column where `needle` first stands in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("the needle is in the text");
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

#[test]
fn unknown_key_from_the_cli_names_file_line_and_column_and_the_nearest_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("typo.toml");
    let text = std::fs::read_to_string(scenario_path("figure2.toml"))
        .unwrap()
        .replacen("speed = 2.5", "sped = 2.5", 1);
    std::fs::write(&path, &text).unwrap();
    let out = marcopolo(&["coverage", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    let (line, column) = position_of(&text, "sped = 2.5");
    let at = format!("{}:{line}:{column}: unknown field `sped`", path.display());
    assert!(err.contains(&at), "{err}");
    assert!(err.contains("did you mean `speed`?"), "{err}");
}

#[test]
fn a_validation_error_names_file_line_and_column_and_a_type_error_says_what_it_found() {
    let dir = tempfile::tempdir().unwrap();
    let figure2 = std::fs::read_to_string(scenario_path("figure2.toml")).unwrap();
    // The third sensor's radius, negative.
    let third = figure2.match_indices("radius = ").nth(2).unwrap().0;
    let end = third + figure2[third..].find('\n').unwrap();
    let text = format!("{}radius = -4.0{}", &figure2[..third], &figure2[end..]);
    let path = dir.path().join("radius.toml");
    std::fs::write(&path, &text).unwrap();
    let err = String::from_utf8(marcopolo(&["sim", path.to_str().unwrap()]).stderr).unwrap();
    let (line, column) = position_of(&text, "-4.0");
    let at = format!(
        "{}:{line}:{column}: sensors[2].radius: must be greater than 0",
        path.display()
    );
    assert!(err.contains(&at), "{err}");
    // A string where an integer is due.
    let text = figure2.replacen("count = 12 ", "count = \"3\" ", 1);
    let path = dir.path().join("count.toml");
    std::fs::write(&path, &text).unwrap();
    let err = String::from_utf8(marcopolo(&["sim", path.to_str().unwrap()]).stderr).unwrap();
    assert!(
        err.contains(r#"expected an integer, found the string "3""#),
        "{err}"
    );
    let (line, column) = position_of(&text, "\"3\"");
    assert!(
        err.contains(&format!("count.toml:{line}:{column}: ")),
        "{err}"
    );
}

#[test]
fn every_file_a_command_writes_is_announced_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str| dir.path().join(name).display().to_string();
    let mut scenario = std::fs::read_to_string(scenario_path("figure2.toml")).unwrap();
    scenario = scenario.replacen("duration = 1200.0", "duration = 60.0", 1);
    let short = file("short.toml");
    std::fs::write(&short, scenario).unwrap();
    let outs = ["t.jsonl", "r.html", "p.svg", "s.json"].map(file);
    let mut args = vec!["sim", short.as_str()];
    for out in &outs {
        args.extend(["--out", out.as_str()]);
    }
    let out = marcopolo_ok(&args);
    let err = String::from_utf8(out.stderr).unwrap();
    for path in &outs {
        assert!(err.contains(&format!("wrote {path}")), "{err}");
        assert!(std::fs::metadata(path).unwrap().len() > 0, "{path}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&outs[3]).unwrap()).unwrap();
    assert_eq!(summary["sim_time"], 60.0);
    // The stdout is the summary's text, not the announcements.
    assert!(!String::from_utf8(out.stdout).unwrap().contains("wrote"));
    let snapshot = file("w.binpb");
    let out = marcopolo_ok(&["snapshot", short.as_str(), "--out", snapshot.as_str()]);
    assert!(String::from_utf8(out.stderr)
        .unwrap()
        .contains(&format!("wrote {snapshot}")));
    // Two pictures, or an extension that says nothing, are refused by name.
    let two = marcopolo(&[
        "sim",
        short.as_str(),
        "--out",
        &file("a.svg"),
        "--render",
        &file("b.png"),
    ]);
    let err = String::from_utf8(two.stderr).unwrap();
    assert!(err.contains("the picture is already written to"), "{err}");
    let unknown = marcopolo(&["sim", short.as_str(), "--out", &file("a.txt")]);
    let err = String::from_utf8(unknown.stderr).unwrap();
    assert!(
        err.contains("a.txt: unknown kind of file") && err.contains(".jsonl (trace)"),
        "{err}"
    );
}

#[test]
fn the_gpu_backend_without_a_runtime_dir_prints_no_error_when_it_works() {
    if marcopolo::fields::gpu::adapters().is_empty() {
        if std::env::var("MARCOPOLO_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_GPU=1 but wgpu sees no adapter");
        }
        eprintln!("SKIPPED: no GPU adapter");
        return;
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args([
            "coverage",
            &scenario_path("figure2.toml"),
            "--backend",
            "gpu",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("error"), "{err}");
}

#[test]
fn missing_scenario_file_is_a_clear_error() {
    let out = marcopolo(&["coverage", "/no/such/file.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("invalid scenario /no/such/file.toml: cannot read the file: "),
        "{err}"
    );
    // The path and the I/O reason, each once.
    assert_eq!(err.matches("/no/such/file.toml").count(), 1, "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn a_bad_scenario_file_names_the_file_and_the_field_once() {
    let dir = tempfile::tempdir().unwrap();
    let figure2 = std::fs::read_to_string(scenario_path("figure2.toml")).unwrap();
    let cell = figure2
        .lines()
        .find(|l| l.starts_with("cell ="))
        .expect("figure2 has a [grid] cell");
    for (name, text, field) in [
        (
            "cell.toml",
            figure2.replacen(cell, "cell = -1", 1),
            "grid.cell",
        ),
        (
            "typo.toml",
            figure2.replacen("speed = 2.5", "sped = 2.5", 1),
            "sped",
        ),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        let out = marcopolo(&["sim", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.matches(name).count(), 1, "{err}");
        // The file, then where in it: `invalid scenario FILE:LINE:COLUMN: …`.
        let at = format!("invalid scenario {}:", path.display());
        assert!(err.contains(&at), "{err}");
        if field == "grid.cell" {
            assert_eq!(err.matches(field).count(), 1, "{err}");
            assert!(err.contains("grid.cell: must be greater than 0"), "{err}");
        } else {
            assert!(err.contains(field), "{err}");
        }
    }
}

#[test]
fn bad_flag_is_a_usage_error() {
    let out = marcopolo(&[
        "coverage",
        &scenario_path("figure2.toml"),
        "--backend",
        "quantum",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("quantum") && err.contains("--backend"),
        "{err}"
    );
}

#[test]
fn every_bundled_scenario_is_valid() {
    let dir = format!("{}/scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = marcopolo(&["coverage", path.to_str().unwrap(), "--json"]);
            assert!(
                out.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            n += 1;
        }
    }
    assert!(n >= 2, "expected at least two bundled scenarios");
}

#[test]
fn bench_rejects_bad_sizes_with_the_flag_name() {
    let out = marcopolo(&["bench", "fields", "--sizes", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--sizes"));
}

#[test]
fn bench_prints_a_row_per_case() {
    let out = marcopolo(&[
        "bench",
        "fields",
        "--sizes",
        "16",
        "--sensors",
        "2,3",
        "--repeats",
        "1",
        "--n-theta",
        "30",
        "--json",
    ]);
    assert!(out.status.success());
    let rows: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows
        .iter()
        .all(|r| r["meval_per_s"].as_f64().unwrap() > 0.0));
}

#[test]
fn bench_game_prints_both_modes() {
    let figure2 = scenario_path("figure2.toml");
    let out = marcopolo_ok(&["bench", "game", &figure2, "--seconds", "0.3", "--json"]);
    let rows: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let modes: Vec<&str> = rows.iter().map(|r| r["mode"].as_str().unwrap()).collect();
    assert_eq!(modes, ["in-process", "grpc"]);
    for r in &rows {
        assert!(r["steps_per_s"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["game_s_per_wall_s"].as_f64().unwrap() > 0.0, "{r}");
        assert_eq!(r["controlled"], 10, "{r}");
    }
}

#[test]
fn bench_game_names_a_bad_flag() {
    let figure2 = scenario_path("figure2.toml");
    for (flag, value) in [
        ("--window", "0"),
        ("--interval", "0.7"),
        ("--controlled", "11"),
    ] {
        let out = marcopolo(&["bench", "game", &figure2, flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(flag), "{flag} {value}: {stderr}");
    }
}

/// Runs with wgpu restricted to a backend this build lacks: no adapter at all.
fn marcopolo_without_adapters(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args(args)
        .env("WGPU_BACKEND", "gl")
        .output()
        .expect("binary runs")
}

#[test]
fn gpu_backend_without_any_adapter_is_a_clear_error() {
    let out = marcopolo_without_adapters(&[
        "coverage",
        &scenario_path("figure2.toml"),
        "--backend",
        "gpu",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn auto_backend_without_any_adapter_uses_the_cpu() {
    let out = marcopolo_without_adapters(&[
        "coverage",
        &scenario_path("figure2.toml"),
        "--backend",
        "auto",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["backend"], "cpu");
}

#[test]
fn auto_backend_picks_the_gpu_only_when_it_is_real() {
    let real_gpu = marcopolo::fields::gpu::adapters()
        .iter()
        .any(|a| !marcopolo::fields::gpu::is_software(a));
    let out = marcopolo_ok(&[
        "coverage",
        &scenario_path("figure2.toml"),
        "--backend",
        "auto",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["backend"], if real_gpu { "gpu" } else { "cpu" });
}

#[test]
fn gpu_backend_from_the_cli_matches_the_cpu() {
    if marcopolo::fields::gpu::adapters().is_empty() {
        if std::env::var("MARCOPOLO_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("MARCOPOLO_REQUIRE_GPU=1 but wgpu sees no adapter");
        }
        eprintln!("SKIPPED: no GPU adapter");
        return;
    }
    let run = |backend: &str| -> serde_json::Value {
        let out = marcopolo_ok(&[
            "coverage",
            &scenario_path("figure2.toml"),
            "--backend",
            backend,
            "--json",
        ]);
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (cpu, gpu) = (run("cpu"), run("gpu"));
    assert_eq!(gpu["backend"], "gpu");
    let (a, b) = (
        cpu["p_track_k"].as_f64().unwrap(),
        gpu["p_track_k"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 1e-4, "{a} vs {b}");
    assert_eq!(cpu["area_coverage"], gpu["area_coverage"]);
}

#[test]
fn plan_prints_path_cost_reward_and_expansions() {
    let out = marcopolo_ok(&[
        "plan",
        &scenario_path("figure2.toml"),
        "--sensor",
        "0",
        "--to",
        "180,140",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["found"], true);
    let path = v["path"].as_array().unwrap();
    assert!(path.len() > 10);
    assert_eq!(path[0], serde_json::json!([21.0, 21.0]));
    assert_eq!(*path.last().unwrap(), serde_json::json!([181.0, 141.0]));
    assert!(v["cost"].as_f64().unwrap() > 0.0 && v["expansions"].as_u64().unwrap() > 0);
    assert!(v["reward"].is_number());
}

#[test]
fn plan_rejects_blocked_goals_unknown_sensors_and_bad_points() {
    let cases: [(&[&str], &str); 3] = [
        (
            &["--sensor", "0", "--to", "55,47"],
            "point (55, 47) is not on a free cell for a ugv; the nearest free cell for a ugv \
             has centre (55, 39)",
        ),
        (
            &["--sensor", "99", "--to", "10,10"],
            "--sensor: unknown sensor id 99 (the valid ids are 0 to 9)",
        ),
        (
            &["--sensor", "0", "--to", "500,10"],
            "lies outside the grid",
        ),
    ];
    for (args, message) in cases {
        let path = scenario_path("figure2.toml");
        let mut full = vec!["plan", path.as_str()];
        full.extend_from_slice(args);
        let out = marcopolo(&full);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
    }
    let out = marcopolo(&[
        "plan",
        &scenario_path("figure2.toml"),
        "--sensor",
        "0",
        "--to",
        "1,nan",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--to"));
}

#[test]
fn place_reports_before_and_after_and_writes_a_loadable_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let placed = dir.path().join("placed.toml");
    let out = marcopolo_ok(&[
        "place",
        &scenario_path("figure2.toml"),
        "--json",
        "--out",
        placed.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (before, after) = (
        v["before"]["p_track_k"].as_f64().unwrap(),
        v["after"]["p_track_k"].as_f64().unwrap(),
    );
    assert!(after >= before, "{before} → {after}");
    assert!(
        v["after"]["area_coverage"].as_f64().unwrap() >= v["min_area_coverage"].as_f64().unwrap()
    );
    let s = marcopolo::world::Scenario::load(&placed).expect("the placed scenario loads");
    let positions = v["positions"].as_array().unwrap();
    for (sensor, p) in s.world.sensors.iter().zip(positions) {
        assert_eq!(sensor.position.x as f64, p[0].as_f64().unwrap());
        assert_eq!(sensor.position.y as f64, p[1].as_f64().unwrap());
    }
    // Comments survive the rewrite.
    assert!(std::fs::read_to_string(&placed)
        .unwrap()
        .contains("# A scene like the paper's Figure 2"));
}
