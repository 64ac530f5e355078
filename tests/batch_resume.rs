//! Batches that survive: `batch --resume`, torn lines, SIGTERM, and
//! `report` refusing mixed or repeated inputs.

use cli_common::{marcopolo, marcopolo_ok, scenario_path};
use std::path::Path;

mod cli_common;

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

fn write_lines(path: &Path, lines: &[&str]) {
    let mut text = String::new();
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

fn batch(
    scenario: &str,
    seeds: &str,
    jobs: &str,
    out: &Path,
    resume: bool,
) -> std::process::Output {
    let mut args = vec![
        "batch",
        scenario,
        "--seeds",
        seeds,
        "--jobs",
        jobs,
        "--out",
        out.to_str().unwrap(),
    ];
    if resume {
        args.push("--resume");
    }
    marcopolo(&args)
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A from-scratch batch of open_field, seeds 0..8.
fn full_batch(dir: &Path) -> (String, std::path::PathBuf, Vec<String>) {
    let scenario = scenario_path("open_field.toml");
    let full = dir.join("full.jsonl");
    let out = batch(&scenario, "0..8", "2", &full, false);
    assert!(out.status.success(), "{}", stderr(&out));
    let full_lines = lines(&full);
    (scenario, full, full_lines)
}

#[test]
fn from_scratch_lines_are_stamped_in_seed_order_and_independent_of_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, _, full) = full_batch(dir.path());
    let one = dir.path().join("one.jsonl");
    let out = batch(&scenario, "0..8", "1", &one, false);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(lines(&one), full, "--jobs changed the file");
    for (i, l) in full.iter().enumerate() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["seed"], i as u64);
        assert!(v["scenario_hash"].as_str().unwrap().starts_with("fnv1a64:"));
        assert_eq!(v["marcopolo_version"], env!("CARGO_PKG_VERSION"));
    }
    // Without --resume an existing file is replaced.
    let out = batch(&scenario, "0..2", "1", &one, false);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(lines(&one), full[..2]);
}

#[test]
fn resume_runs_only_the_missing_seeds_and_ends_as_a_fresh_batch() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, _, full) = full_batch(dir.path());
    // Seeds 5, 0 and 1 held, out of order; seed 0's line marked, to see it is
    // kept and not run again.
    let marked = full[0].replace("\"detections\":", "\"detections\":9999");
    assert_ne!(marked, full[0]);
    let partial = dir.path().join("partial.jsonl");
    write_lines(&partial, &[&full[5], &marked, &full[1]]);
    let out = batch(&scenario, "0..8", "2", &partial, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("3 of 8 seeds done, 5 to run"), "{err}");
    assert!(err.contains("5 runs in"), "{err}");
    let mut expected = full.clone();
    expected[0] = marked;
    assert_eq!(lines(&partial), expected);
    // Resuming a finished batch runs nothing.
    let out = batch(&scenario, "0..8", "2", &partial, true);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("0 runs in"), "{}", stderr(&out));
    assert_eq!(lines(&partial), expected);
    // Resuming into a file that does not exist starts the batch.
    let fresh = dir.path().join("fresh.jsonl");
    let out = batch(&scenario, "0..8", "2", &fresh, true);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(lines(&fresh), full);
}

#[test]
fn a_torn_last_line_is_cut_away_and_run_again() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, _, full) = full_batch(dir.path());
    let partial = dir.path().join("torn.jsonl");
    let mut text = format!("{}\n{}\n{}\n", full[0], full[1], full[2]);
    text.push_str(&full[3][..full[3].len() / 2]);
    std::fs::write(&partial, &text).unwrap();
    // report does not read a torn line as a summary.
    let out = marcopolo(&["report", partial.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("torn.jsonl:4") && stderr(&out).contains("--resume"),
        "{}",
        stderr(&out)
    );
    let out = batch(&scenario, "0..8", "2", &partial, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("torn.jsonl:4: torn last line") && err.contains("3 of 8 seeds done"),
        "{err}"
    );
    assert_eq!(lines(&partial), full);
    // A whole last line that only lacks its newline is kept.
    let cut = dir.path().join("cut.jsonl");
    std::fs::write(&cut, format!("{}\n{}", full[0], full[1])).unwrap();
    let out = batch(&scenario, "0..8", "2", &cut, true);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("2 of 8 seeds done"),
        "{}",
        stderr(&out)
    );
    assert_eq!(lines(&cut), full);
}

#[test]
fn resume_refuses_a_file_of_another_scenario_version_or_format() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, full) = full_batch(dir.path());
    let figure2 = scenario_path("figure2.toml");
    let check = |name: &str, text: String, wants: &[&str]| {
        let path = dir.path().join(name);
        std::fs::write(&path, &text).unwrap();
        let out = batch(&figure2, "0..2", "1", &path, true);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = stderr(&out);
        assert!(err.contains(&format!("{name}:1")), "{err}");
        for w in wants {
            assert!(err.contains(w), "{name}: no {w:?} in {err}");
        }
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            text,
            "{name} changed"
        );
    };
    check(
        "other.jsonl",
        format!("{}\n", full[0]),
        &["another scenario", "figure2.toml has fnv1a64:"],
    );
    // Same scenario, another version.
    let out_f2 = dir.path().join("f2.jsonl");
    let out = batch(&figure2, "0..1", "1", &out_f2, false);
    assert!(out.status.success(), "{}", stderr(&out));
    let f2 = lines(&out_f2).remove(0);
    let old = f2.replace(
        &format!("\"marcopolo_version\":\"{}\"", env!("CARGO_PKG_VERSION")),
        "\"marcopolo_version\":\"0.0.1\"",
    );
    assert_ne!(old, f2);
    check("version.jsonl", format!("{old}\n"), &["marcopolo 0.0.1"]);
    // A file from before the stamp.
    let v: serde_json::Value = serde_json::from_str(&f2).unwrap();
    let mut map = v.as_object().unwrap().clone();
    map.remove("scenario_hash");
    map.remove("marcopolo_version");
    check(
        "unstamped.jsonl",
        format!("{}\n", serde_json::Value::Object(map)),
        &["no scenario_hash"],
    );
}

#[cfg(unix)]
#[test]
fn sigterm_stops_after_the_runs_in_flight_with_whole_lines() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long.jsonl");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_marcopolo"))
        .args([
            "batch",
            &scenario_path("figure2.toml"),
            "--seeds",
            "0..2000",
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read_to_string(&out).map_or(0, |t| t.lines().count()) < 1 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no line written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: signalling our own child, whose pid we hold.
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) },
        0
    );
    let deadline = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            panic!("the batch did not stop after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.ends_with('\n'));
    let n = text.lines().count();
    assert!((1..2000).contains(&n), "{n} lines");
    for l in text.lines() {
        serde_json::from_str::<serde_json::Value>(l).expect("a whole line");
    }
    assert!(
        err.contains("stopped by SIGTERM") && err.contains(&format!("{n} of 2000 seeds done")),
        "{err}"
    );
}

#[test]
fn report_refuses_mixed_scenarios_and_repeated_seeds_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let (_, full_path, full) = full_batch(dir.path());
    let full_name = full_path.to_str().unwrap();
    let again = dir.path().join("again.jsonl");
    write_lines(&again, &[&full[2], &full[3]]);
    let again_name = again.to_str().unwrap();
    let out = marcopolo(&["report", full_name, again_name]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("seed 2 at")
            && err.contains("full.jsonl:3")
            && err.contains("again.jsonl:1")
            && err.contains("seed 3 at"),
        "{err}"
    );
    let out = marcopolo_ok(&["report", full_name, again_name, "--allow-mixed"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("10 runs"));

    let f2 = dir.path().join("f2.jsonl");
    let out = batch(&scenario_path("figure2.toml"), "0..2", "1", &f2, false);
    assert!(out.status.success(), "{}", stderr(&out));
    let f2_name = f2.to_str().unwrap();
    let out = marcopolo(&["report", full_name, f2_name]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("mix scenarios") && err.contains("full.jsonl") && err.contains("f2.jsonl"),
        "{err}"
    );
    let out = marcopolo_ok(&["report", full_name, f2_name, "--allow-mixed", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["runs"], 10);

    // Unstamped (older) files are one unknown scenario: alone they pass,
    // next to stamped ones they mix.
    let old = dir.path().join("old.jsonl");
    let unstamped: Vec<String> = full
        .iter()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            let m = v.as_object_mut().unwrap();
            m.remove("scenario_hash");
            m.remove("marcopolo_version");
            v.to_string()
        })
        .collect();
    write_lines(
        &old,
        &unstamped.iter().map(String::as_str).collect::<Vec<_>>(),
    );
    let out = marcopolo_ok(&["report", old.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("8 runs"));
    let out = marcopolo(&["report", old.to_str().unwrap(), f2_name]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("unknown scenario"),
        "{}",
        stderr(&out)
    );
}
