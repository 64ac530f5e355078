//! `compare` from the command line: common random numbers, paired differences,
//! determinism over `--jobs`, clear errors for bad `--vary` flags, the chart;
//! and `report`'s Student-t intervals over per-run values, which it shares.

use cli_common::{marcopolo, marcopolo_ok, scenario_path};
use serde_json::Value;

mod cli_common;

/// figure2 cut to 300 s, for speed.
fn short_scenario(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string(scenario_path("figure2.toml"))
        .unwrap()
        .replace("duration = 1200.0", "duration = 300.0");
    assert!(text.contains("duration = 300.0"));
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn compare_json(args: &[&str]) -> Value {
    let mut all = vec!["compare"];
    all.extend_from_slice(args);
    all.push("--json");
    let out = marcopolo_ok(&all);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Fails with a message containing every one of `needles`.
fn fails_naming(args: &[&str], needles: &[&str]) {
    let out = marcopolo(args);
    assert!(!out.status.success(), "{args:?} succeeded");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    for needle in needles {
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
    }
}

#[test]
fn a_variant_identical_to_the_baseline_differs_by_exactly_zero() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let v = compare_json(&[
        &scenario,
        "--vary",
        "pursuit.capture_radius=3,3",
        "--runs",
        "4",
        "--jobs",
        "2",
    ]);
    let variants = v["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 2);
    assert_eq!(variants[0]["settings"]["pursuit.capture_radius"], 3);
    assert_eq!(variants[0]["baseline"], true);
    assert_eq!(variants[0]["metrics"], variants[1]["metrics"]);
    assert_eq!(v["seeds"]["from"], 1);
    assert_eq!(v["seeds"]["to"], 5);
    let diffs = v["differences"].as_array().unwrap();
    assert_eq!(diffs.len(), 1);
    let metrics = diffs[0]["metrics"].as_object().unwrap();
    assert_eq!(metrics.len(), 9);
    let mut checked = 0;
    for (key, d) in metrics {
        if d.is_null() {
            continue;
        }
        assert_eq!(d["mean"].as_f64(), Some(0.0), "{key}: {d}");
        if d["n"].as_u64().unwrap() > 1 {
            assert_eq!(d["half_width"].as_f64(), Some(0.0), "{key}: {d}");
            assert_eq!(d["sd"].as_f64(), Some(0.0), "{key}: {d}");
        } else {
            assert!(d["half_width"].is_null(), "{key}: {d}");
        }
        checked += 1;
    }
    assert!(checked >= 7, "{metrics:?}");
    // The per-variant rates are shares of the targets that entered.
    let rate = &variants[0]["metrics"]["capture_rate"];
    let m = rate["mean"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&m));
    assert_eq!(rate["n"], 4);
}

#[test]
fn two_strategies_give_different_rows_and_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let args = [
        "compare",
        &scenario,
        "--vary",
        "game.strategy=reward,static",
        "--runs",
        "3",
    ];
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v: Value = serde_json::from_slice(&marcopolo_ok(&json_args).stdout).unwrap();
    let variants = v["variants"].as_array().unwrap();
    assert_eq!(variants[0]["label"], "game.strategy=reward");
    assert_eq!(variants[1]["label"], "game.strategy=static");
    assert_ne!(variants[0]["metrics"], variants[1]["metrics"]);
    // Static sensors never move.
    let still = &variants[1]["metrics"]["distance_per_sensor"];
    assert_eq!(still["mean"].as_f64(), Some(0.0), "{still}");
    let text = String::from_utf8(marcopolo_ok(&args).stdout).unwrap();
    assert!(
        text.contains("| 0 | game.strategy=reward (baseline) |")
            && text.contains("| 1 | game.strategy=static |")
            && text.contains("Paired differences")
            && text.contains("±")
            && text.contains("Student's t"),
        "{text}"
    );
}

#[test]
fn the_result_does_not_depend_on_jobs_and_variants_form_the_product_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let run = |jobs: &str| {
        let out = marcopolo_ok(&[
            "compare",
            &scenario,
            "--vary",
            "game.strategy=reward,random_walk",
            "--vary",
            "pursuit.strategy=paper,intercept",
            "--seeds",
            "3..6",
            "--jobs",
            jobs,
            "--json",
        ]);
        String::from_utf8(out.stdout).unwrap()
    };
    let one = run("1");
    assert_eq!(one, run("2"));
    let v: Value = serde_json::from_str(&one).unwrap();
    let labels: Vec<&str> = v["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["label"].as_str().unwrap())
        .collect();
    assert_eq!(
        labels,
        [
            "game.strategy=reward, pursuit.strategy=paper",
            "game.strategy=reward, pursuit.strategy=intercept",
            "game.strategy=random_walk, pursuit.strategy=paper",
            "game.strategy=random_walk, pursuit.strategy=intercept",
        ]
    );
    assert_eq!(v["differences"].as_array().unwrap().len(), 3);
    assert_eq!(v["runs_per_variant"], 3);
}

#[test]
fn bad_vary_flags_fail_naming_the_key() {
    let s = scenario_path("figure2.toml");
    let base = ["compare", s.as_str(), "--runs", "2", "--vary"];
    let with = |vary: &'static str| {
        let mut a = base.to_vec();
        a.push(vary);
        a
    };
    fails_naming(&with("nosuch=1,2"), &["--vary", "nosuch", "section.key"]);
    fails_naming(&with("game.strategy=fly"), &["game.strategy", "fly"]);
    fails_naming(&with("game.strategy="), &["game.strategy", "no values"]);
    fails_naming(
        &with("game.strategy=reward,,static"),
        &["game.strategy", "empty"],
    );
    fails_naming(&with("game.nosuch=1"), &["game.nosuch", "nosuch"]);
    fails_naming(
        &with("pursuit.capture_radius=-1"),
        &["pursuit.capture_radius"],
    );
    fails_naming(&with("sensors.radius=3"), &["sensors", "not a table"]);
    fails_naming(&with("game.seed=1,2"), &["game.seed", "--seeds"]);
    fails_naming(&with("game.strategy"), &["game.strategy", "KEY=V1,V2"]);
    let mut twice = with("game.strategy=reward");
    twice.extend(["--vary", "game.strategy=static"]);
    fails_naming(&twice, &["game.strategy", "twice"]);
    let mut huge = with("targets.count=1,2,3,4,5,6,7,8,9,10,11");
    huge.extend(["--vary", "game.dt=1,2,3,4,5,6,7,8,9,10"]);
    huge.extend(["--vary", "game.duration=1,2,3,4,5,6,7,8,9,10"]);
    fails_naming(&huge, &["--vary", "more than 1000 variants"]);
    let mut gif = with("game.strategy=reward,static");
    gif.extend(["--png", "/tmp/chart.gif"]);
    fails_naming(&gif, &["--png", ".png"]);
}

#[test]
fn the_chart_names_the_variants() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let svg = dir.path().join("chart.svg");
    let png = dir.path().join("chart.png");
    marcopolo_ok(&[
        "compare",
        &scenario,
        "--vary",
        "game.strategy=reward,static,random_walk",
        "--runs",
        "2",
        "--svg",
        svg.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"), "{text}");
    for name in [
        "game.strategy=reward",
        "game.strategy=static",
        "game.strategy=random_walk",
        "capture rate",
        "investigation success",
    ] {
        assert!(text.contains(name), "{name} missing");
    }
    assert!(std::fs::read(&png)
        .unwrap()
        .starts_with(b"\x89PNG\r\n\x1a\n"));
}

#[test]
fn the_chart_says_its_seeds_and_shared_settings_and_a_missing_value_is_na() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let svg = dir.path().join("chart.svg");
    let json = dir.path().join("table.json");
    let out = marcopolo_ok(&[
        "compare",
        &scenario,
        // Static sensors investigate nothing: their success share has no value.
        "--vary",
        "game.strategy=reward,static",
        "--vary",
        "targets.count=6",
        "--seeds",
        "3..5",
        "--out",
        svg.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("seeds 3–4 (2 each"),
        "no seed range in the title"
    );
    assert!(
        text.contains("all with targets.count = 6"),
        "no shared setting in the title"
    );
    assert!(
        text.contains(">\nn/a\n<"),
        "a missing value is not drawn as n/a"
    );
    let table: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(table["seeds"]["from"], 3);
    let err = String::from_utf8(out.stderr).unwrap();
    for path in [&svg, &json] {
        assert!(err.contains(&format!("wrote {}", path.display())), "{err}");
    }
}

/// t_{0.975, df} for the small df used below.
fn t975(df: usize) -> f64 {
    [f64::NAN, 12.706205, 4.302653, 3.182446, 2.776445, 2.570582][df]
}

#[test]
fn report_uses_student_t_over_per_run_means() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let runs = dir.path().join("runs.jsonl");
    let runs = runs.to_str().unwrap();
    marcopolo_ok(&["batch", &scenario, "--runs", "5", "--out", runs]);
    let summaries: Vec<Value> = std::fs::read_to_string(runs)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let v: Value =
        serde_json::from_slice(&marcopolo_ok(&["report", runs, "--json"]).stdout).unwrap();
    assert_eq!(v["runs"], 5);
    let check = |name: &str, per_run: Vec<f64>| {
        let e = &v["metrics"][name];
        let n = per_run.len();
        if n == 0 {
            assert!(e.is_null(), "{name}: {e}");
            return;
        }
        assert_eq!(e["n"].as_u64(), Some(n as u64), "{name}: {e}");
        let mean = per_run.iter().sum::<f64>() / n as f64;
        assert!(
            (e["mean"].as_f64().unwrap() - mean).abs() < 1e-9,
            "{name}: {e}"
        );
        if n == 1 {
            assert!(
                e["half_width"].is_null() && e["ci_low"].is_null(),
                "{name}: {e}"
            );
            return;
        }
        let sd = (per_run.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let half = t975(n - 1) * sd / (n as f64).sqrt();
        assert!(
            (e["half_width"].as_f64().unwrap() - half).abs() < 1e-5 * (1.0 + half),
            "{name}: {e}"
        );
        // The old keys stay.
        assert!((e["ci_low"].as_f64().unwrap() - (mean - half)).abs() < 1e-5 * (1.0 + half));
        assert!((e["std"].as_f64().unwrap() - sd).abs() < 1e-9);
    };
    let mean = |a: &Value| {
        let a = a.as_array().unwrap();
        (!a.is_empty()).then(|| a.iter().map(|x| x.as_f64().unwrap()).sum::<f64>() / a.len() as f64)
    };
    check(
        "time to capture (s)",
        summaries
            .iter()
            .filter_map(|s| mean(&s["capture_times"]))
            .collect(),
    );
    check(
        "distance per sensor (m)",
        summaries
            .iter()
            .filter_map(|s| mean(&s["distance_per_sensor"]))
            .collect(),
    );
    let share = |s: &Value, a: &str, b: &str| {
        let b = s[b].as_f64().unwrap();
        (b > 0.0).then(|| s[a].as_f64().unwrap() / b)
    };
    check(
        "captures by pursuer",
        summaries
            .iter()
            .filter_map(|s| share(s, "captures_by_pursuer", "targets_entered"))
            .collect(),
    );
    check(
        "investigation success",
        summaries
            .iter()
            .filter_map(|s| share(s, "investigations_succeeded", "investigations"))
            .collect(),
    );
    let text = String::from_utf8(marcopolo_ok(&["report", runs]).stdout).unwrap();
    assert!(
        text.contains("Student's t") && text.contains("not pooled"),
        "{text}"
    );
    // One run: a mean without an interval, never NaN.
    let one = dir.path().join("one.jsonl");
    std::fs::write(&one, format!("{}\n", summaries[0])).unwrap();
    let out = marcopolo_ok(&["report", one.to_str().unwrap(), "--json"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("NaN"), "{text}");
    let v: Value = serde_json::from_str(&text).unwrap();
    assert!(v["metrics"]["capture rate"]["ci_high"].is_null());
    assert_eq!(v["metrics"]["capture rate"]["n"], 1);
}

#[test]
fn imperfect_sensors_add_their_books_to_compare_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let v = compare_json(&[
        &scenario,
        "--vary",
        "sensing.false_alarm_rate=0,60",
        "--vary",
        "sensing.association=gated_nearest",
        "--runs",
        "3",
    ]);
    let keys: Vec<&str> = v["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["key"].as_str().unwrap())
        .collect();
    for key in [
        "pursuits",
        "pursuits_of_false_tracks",
        "false_pursuit_share",
        "investigations_of_false_tracks",
        "false_tracks",
        "misassociated_detections",
    ] {
        assert!(keys.contains(&key), "{key} not in {keys:?}");
    }
    let variants = v["variants"].as_array().unwrap();
    let false_tracks = |i: usize| {
        variants[i]["metrics"]["false_tracks"]["mean"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(false_tracks(0), 0.0, "no false alarms, no false tracks");
    // 60 an hour per sensor, 10 sensors, 300 s: about 50 alarms a run.
    assert!(false_tracks(1) > 1.0, "{}", false_tracks(1));
    // A batch of such runs: report shows the books too.
    let text = std::fs::read_to_string(&scenario).unwrap()
        + "\n[sensing]\nfalse_alarm_rate = 60.0\nassociation = \"gated_nearest\"\n";
    let noisy = dir.path().join("noisy.toml");
    std::fs::write(&noisy, text).unwrap();
    let runs = dir.path().join("runs.jsonl");
    let runs = runs.to_str().unwrap();
    marcopolo_ok(&[
        "batch",
        noisy.to_str().unwrap(),
        "--runs",
        "2",
        "--out",
        runs,
    ]);
    let r: Value =
        serde_json::from_slice(&marcopolo_ok(&["report", runs, "--json"]).stdout).unwrap();
    assert!(
        r["metrics"]["false tracks"]["mean"].as_f64().unwrap() > 0.0,
        "{r}"
    );
    assert!(
        r["metrics"].get("misassociated detections").is_some(),
        "{r}"
    );
}

#[test]
fn the_front_is_every_variant_no_other_beats_on_captures_and_distance() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let v = compare_json(&[
        &scenario,
        "--vary",
        "game.idle=stay,waypoint",
        "--vary",
        "game.idle_speed=0.3,1",
        "--vary",
        "game.deploy=true,false",
        "--runs",
        "3",
    ]);
    let point = |i: usize| {
        let m = &v["variants"][i]["metrics"];
        (
            m["distance_per_sensor"]["mean"].as_f64().unwrap(),
            m["capture_rate"]["mean"].as_f64().unwrap(),
        )
    };
    let n = v["variants"].as_array().unwrap().len();
    assert_eq!(n, 8);
    let beaten = |i: usize| {
        let (xi, yi) = point(i);
        (0..n).any(|j| {
            let (xj, yj) = point(j);
            j != i && xj <= xi && yj >= yi && (xj < xi || yj > yi)
        })
    };
    let mut expected: Vec<usize> = (0..n).filter(|&i| !beaten(i)).collect();
    expected.sort_by(|&a, &b| point(a).0.total_cmp(&point(b).0).then(a.cmp(&b)));
    let front: Vec<usize> = v["front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["variant"].as_u64().unwrap() as usize)
        .collect();
    assert!(!front.is_empty());
    assert_eq!(front, expected);
    for f in v["front"].as_array().unwrap() {
        let i = f["variant"].as_u64().unwrap() as usize;
        assert_eq!(f["label"], v["variants"][i]["label"]);
    }
    // Drawn above the panels with --front (and in every PNG), named in the tables.
    let svg = dir.path().join("front.svg");
    let out = marcopolo_ok(&[
        "compare",
        &scenario,
        "--vary",
        "game.idle=stay,waypoint",
        "--runs",
        "2",
        "--front",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    for name in [
        "capture rate against distance",
        "captures by pursuer against distance",
        "distance per sensor (m)",
    ] {
        assert!(text.contains(name), "{name} missing");
    }
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.contains("On the front"), "{printed}");
    let plain = dir.path().join("plain.svg");
    marcopolo_ok(&[
        "compare",
        &scenario,
        "--vary",
        "game.idle=stay,waypoint",
        "--runs",
        "2",
        "--svg",
        plain.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&plain).unwrap();
    assert!(
        !text.contains("against distance"),
        "no front without --front"
    );
}
