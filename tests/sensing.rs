//! Imperfect sensors (`[sensing]`): the false-alarm process against its rate
//! and its disc, the detection probability against the share of detected
//! entries, the books against the trace, and the defaults against today's
//! game.

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::{Game, Summary};
use marcopolo::world::Scenario;
use serde_json::Value;
use std::collections::BTreeMap;

fn figure2_with(extra: &str) -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");
    let text = std::fs::read_to_string(path).unwrap() + "\n" + extra;
    Scenario::from_toml_str(&text, "figure2 + extra").unwrap()
}

fn run(s: &Scenario, seed: u64) -> (Summary, Vec<Value>) {
    let mut trace = Vec::new();
    let mut backend = CpuBackend::new();
    let game = Game::new(s, &mut backend, seed, Some(&mut trace)).unwrap();
    let (summary, _) = game.run().unwrap();
    let records = std::str::from_utf8(&trace)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (summary, records)
}

fn of_type<'a>(records: &'a [Value], ty: &str) -> Vec<&'a Value> {
    records.iter().filter(|r| r["type"] == ty).collect()
}

/// The Kolmogorov–Smirnov statistic of `sample` against the uniform on [0, 1).
fn ks_uniform(mut sample: Vec<f64>) -> f64 {
    sample.sort_by(f64::total_cmp);
    let n = sample.len() as f64;
    sample
        .iter()
        .enumerate()
        .map(|(i, &x)| (x - i as f64 / n).max((i + 1) as f64 / n - x))
        .fold(0.0, f64::max)
}

#[test]
fn false_alarms_follow_their_rate_and_fill_their_disc_uniformly() {
    // Four static sensors of radius 10 in a 100 m square, no targets, no
    // detection noise: every report is a false alarm at its true place.
    let rate_per_hour = 360.0;
    let mut text = String::from(
        "[area]\npolygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]\n\
         [grid]\ncell = 5.0\n[coverage]\nk = 2\nn_theta = 16\nn_rho = 32\n\
         [targets]\ncount = 0\n[game]\nstrategy = \"static\"\nduration = 1200.0\n\
         [noise]\ndetection = 0.0\n",
    );
    text += &format!("[sensing]\nfalse_alarm_rate = {rate_per_hour}\n");
    let centres = [[20.0, 20.0], [80.0, 20.0], [20.0, 80.0], [80.0, 80.0]];
    for c in centres {
        text += &format!(
            "[[sensors]]\nkind = \"ugv\"\nposition = [{}, {}]\nradius = 10.0\nspeed = 2.5\n",
            c[0], c[1]
        );
    }
    let scenario = Scenario::from_toml_str(&text, "false alarms").unwrap();
    let seeds = 1..=5u64;
    let mut per_sensor_run = Vec::new();
    let (mut radial, mut angular) = (Vec::new(), Vec::new());
    for seed in seeds.clone() {
        let (summary, records) = run(&scenario, seed);
        let alarms = of_type(&records, "false_alarm");
        assert_eq!(
            summary.sensing.as_ref().unwrap().false_alarms as usize,
            alarms.len()
        );
        let mut counts = [0u32; 4];
        for a in alarms {
            let j = a["sensor"].as_u64().unwrap() as usize;
            counts[j] += 1;
            let (x, y) = (
                a["position"][0].as_f64().unwrap(),
                a["position"][1].as_f64().unwrap(),
            );
            let (dx, dy) = (x - centres[j][0], y - centres[j][1]);
            // Uniform in the disc: (r/R)² and the angle are uniform.
            radial.push((dx * dx + dy * dy) / 100.0);
            angular.push(dy.atan2(dx).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU);
        }
        per_sensor_run.extend(counts);
    }
    // Counts: Poisson with mean rate × duration per sensor and run; a χ² of
    // the 20 counts against that mean (19 degrees of freedom: 43.8 at 0.999).
    let expected = rate_per_hour * 1200.0 / 3600.0;
    let chi2: f64 = per_sensor_run
        .iter()
        .map(|&o| (o as f64 - expected).powi(2) / expected)
        .sum();
    let total: u32 = per_sensor_run.iter().sum();
    let mean = total as f64 / per_sensor_run.len() as f64;
    assert!(chi2 < 43.8, "χ² = {chi2}, counts {per_sensor_run:?}");
    assert!(
        (mean - expected).abs() < 4.0 * (expected / 20.0).sqrt(),
        "mean {mean}"
    );
    // Placement: Kolmogorov–Smirnov at 0.001 (1.95 / √n).
    let n = radial.len() as f64;
    assert!(
        radial.iter().all(|&u| u <= 1.0 + 1e-5),
        "a false alarm left its disc"
    );
    let critical = 1.95 / n.sqrt();
    assert!(
        ks_uniform(radial) < critical,
        "radius not uniform in the disc"
    );
    assert!(ks_uniform(angular) < critical, "angle not uniform");
}

#[test]
fn the_share_of_detected_entries_is_p_detect() {
    let p = 0.6;
    let scenario = figure2_with(&format!("[sensing]\np_detect = {p}\n"));
    let (mut entries, mut missed) = (0u32, 0u32);
    for seed in 1..=12 {
        let (summary, _) = run(&scenario, seed);
        let books = summary.sensing.unwrap();
        // Every detection is made at an entry.
        assert_eq!(summary.detections, books.entries - books.missed_entries);
        entries += books.entries;
        missed += books.missed_entries;
    }
    let share = 1.0 - missed as f64 / entries as f64;
    let sd = (p * (1.0 - p) / entries as f64).sqrt();
    assert!(entries > 100, "too few entries ({entries}) to judge");
    assert!(
        (share - p).abs() < 4.0 * sd,
        "share {share} over {entries} entries"
    );
}

#[test]
fn perfect_sensors_keep_no_books_and_write_no_new_records() {
    let (summary, records) = run(&figure2_with(""), 3);
    assert!(summary.sensing.is_none());
    assert!(serde_json::to_value(&summary)
        .unwrap()
        .get("sensing")
        .is_none());
    assert!(of_type(&records, "false_alarm").is_empty());
    assert!(of_type(&records, "associate").is_empty());
}

#[test]
fn the_books_of_gated_association_agree_with_the_trace() {
    let scenario =
        figure2_with("[sensing]\nassociation = \"gated_nearest\"\nfalse_alarm_rate = 6.0\n");
    let mut saw_false_and_wrong = (false, false);
    for seed in 1..=4 {
        let (summary, records) = run(&scenario, seed);
        let books = summary.sensing.clone().unwrap();
        // Recount from the `associate` records: per track, sources.
        let mut sources: BTreeMap<u64, BTreeMap<Option<u64>, u32>> = BTreeMap::new();
        let associations = of_type(&records, "associate");
        for a in &associations {
            let track = a["track"].as_u64().unwrap();
            *sources
                .entry(track)
                .or_default()
                .entry(a["source"].as_u64())
                .or_default() += 1;
        }
        assert_eq!(books.tracks_started as usize, sources.len());
        let started = associations.iter().filter(|a| a["started"] == true).count();
        assert_eq!(started, sources.len(), "one start per track");
        let (mut false_tracks, mut wrong) = (0, 0);
        for counts in sources.values() {
            let total: u32 = counts.values().sum();
            let fa = counts.get(&None).copied().unwrap_or(0);
            let label = if 2 * fa > total {
                None
            } else {
                let mut best = (0, 0);
                for (s, &n) in counts {
                    if let Some(id) = s {
                        if n > best.0 {
                            best = (n, *id);
                        }
                    }
                }
                Some(best.1)
            };
            false_tracks += u32::from(label.is_none());
            wrong += counts
                .iter()
                .filter(|(s, _)| **s != label)
                .map(|(_, n)| n)
                .sum::<u32>();
        }
        assert_eq!(books.false_tracks, false_tracks);
        assert_eq!(books.misassociated_detections, wrong);
        // Every raised alarm and real detection was delivered or is still
        // held by a sensor with no neighbour.
        assert!(associations.len() as u32 <= books.false_alarms + summary.detections);
        saw_false_and_wrong.0 |= false_tracks > 0;
        saw_false_and_wrong.1 |= wrong > 0;
        // No id leaks into decisions: deployments name tracks that exist.
        for d in of_type(&records, "deploy") {
            assert!(sources.contains_key(&d["target"].as_u64().unwrap()));
        }
    }
    assert!(
        saw_false_and_wrong.0 && saw_false_and_wrong.1,
        "these runs should include false tracks and wrong associations"
    );
}

#[test]
fn a_seed_fixes_a_run_with_imperfect_sensors() {
    let scenario = figure2_with(
        "[sensing]\np_detect = 0.8\nfalse_alarm_rate = 12.0\nassociation = \"gated_nearest\"\n",
    );
    let (a, ta) = run(&scenario, 7);
    let (b, tb) = run(&scenario, 7);
    assert_eq!(a, b);
    assert_eq!(ta, tb);
}
