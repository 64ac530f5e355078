//! What sensors with no task do (`[game] idle`, `idle_speed`) and whether the
//! planner deploys them (`[game] deploy`): the presets of `strategy` as the
//! keys they stand for, the refusals of bad and contradictory values, and
//! idle motion that is seeded, slowed by `idle_speed` and combined with
//! deployments.

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::{Game, Summary};
use marcopolo::world::{IdleMotion, Scenario};

const FIGURE2: &str = include_str!("../scenarios/figure2.toml");
const PRESET_LINE: &str = "strategy = \"reward\"";

/// The bundled scenario with its `[game] strategy` line replaced by `game`
/// (several lines, or none) and a shorter game.
fn figure2_with(game: &str) -> Result<Scenario, String> {
    assert!(
        FIGURE2.contains(PRESET_LINE),
        "figure2.toml names its strategy"
    );
    let start = FIGURE2.find(PRESET_LINE).unwrap();
    let end = start + FIGURE2[start..].find('\n').unwrap();
    let text = format!("{}{game}{}", &FIGURE2[..start], &FIGURE2[end..])
        .replace("duration = 1200.0", "duration = 400.0");
    Scenario::from_toml_str(&text, "figure2").map_err(|e| e.to_string())
}

fn run(s: &Scenario, seed: u64) -> (Summary, Vec<u8>) {
    let mut trace = Vec::new();
    let mut backend = CpuBackend::new();
    let game = Game::new(s, &mut backend, seed, Some(&mut trace)).unwrap();
    (game.run().unwrap().0, trace)
}

fn total_distance(s: &Summary) -> f64 {
    s.distance_per_sensor.iter().sum()
}

#[test]
fn each_preset_is_the_game_of_its_spelled_out_keys() {
    let same = [
        ("strategy = \"reward\"", "deploy = true\nidle = \"stay\""),
        ("strategy = \"reward\"", ""),
        ("strategy = \"static\"", "deploy = false"),
        ("strategy = \"static\"", "deploy = false\nidle = \"stay\""),
        (
            "strategy = \"random_walk\"",
            "deploy = false\nidle = \"waypoint\"",
        ),
        (
            "strategy = \"reward\"\nidle = \"waypoint\"",
            "deploy = true\nidle = \"waypoint\"",
        ),
        // A preset with the keys it implies, written alike, is no contradiction.
        ("strategy = \"static\"\nidle = \"stay\"", "deploy = false"),
    ];
    for (preset, spelled) in same {
        let (a, b) = (
            figure2_with(preset).unwrap(),
            figure2_with(spelled).unwrap(),
        );
        assert_eq!(a.game, b.game, "{preset:?} against {spelled:?}");
        let ((sa, ta), (sb, tb)) = (run(&a, 2), run(&b, 2));
        assert_eq!(sa, sb, "{preset:?} against {spelled:?}");
        assert!(ta == tb, "{preset:?} against {spelled:?}: traces differ");
    }
    let walk = figure2_with("strategy = \"random_walk\"").unwrap();
    assert_eq!(
        (walk.game.deploy, walk.game.idle),
        (false, IdleMotion::Waypoint)
    );
    assert_eq!(walk.game.strategy_label(), "randomwalk");
    let both = figure2_with("idle = \"waypoint\"").unwrap();
    assert_eq!(both.game.strategy_label(), "reward+waypoint");
}

#[test]
fn a_key_that_contradicts_its_preset_is_refused_naming_both() {
    for (game, field, words) in [
        (
            "strategy = \"static\"\ndeploy = true",
            "game.deploy",
            "deploy = false",
        ),
        (
            "strategy = \"random_walk\"\nidle = \"stay\"",
            "game.idle",
            "idle = \"waypoint\"",
        ),
        (
            "strategy = \"reward\"\ndeploy = false",
            "game.deploy",
            "deploy = true",
        ),
        (
            "strategy = \"static\"\nidle = \"waypoint\"",
            "game.idle",
            "idle = \"stay\"",
        ),
    ] {
        let err = figure2_with(game).unwrap_err();
        for needle in [field, "game.strategy", words, "contradicts"] {
            assert!(err.contains(needle), "{game:?}: {err}");
        }
    }
}

#[test]
fn bad_idle_values_are_refused_naming_the_key() {
    for (game, needles) in [
        ("idle = \"fly\"", &["idle", "fly", "waypoint"][..]),
        ("idle = 3", &["idle"][..]),
        ("deploy = \"yes\"", &["deploy", "yes"][..]),
        ("idle_speed = 0.0", &["game.idle_speed", "(0, 1]"][..]),
        ("idle_speed = 1.5", &["game.idle_speed", "(0, 1]"][..]),
        ("idle_speed = -0.3", &["game.idle_speed", "(0, 1]"][..]),
        ("idle_speed = nan", &["game.idle_speed"][..]),
        ("idle_speed = \"fast\"", &["idle_speed", "fast"][..]),
    ] {
        let err = figure2_with(game).unwrap_err();
        for needle in needles {
            assert!(err.contains(needle), "{game:?}: {err}");
        }
    }
    let ok = figure2_with("idle_speed = 1.0").unwrap();
    assert_eq!(ok.game.idle_speed, 1.0);
}

#[test]
fn waypoint_walkers_are_deployed_too_and_the_run_is_seeded() {
    let walk = figure2_with("strategy = \"random_walk\"").unwrap();
    let both = figure2_with("idle = \"waypoint\"").unwrap();
    let still = figure2_with("").unwrap();
    let (mut by_pursuer, mut walked, mut deployed_walked, mut stood) = (0, 0.0, 0.0, 0.0);
    for seed in 1..=4 {
        let (b, tb) = run(&both, seed);
        let (again, tagain) = run(&both, seed);
        assert_eq!(b, again, "seed {seed}");
        assert!(tb == tagain, "seed {seed}: traces differ");
        let (w, _) = run(&walk, seed);
        assert_eq!(
            w.captures_by_pursuer, 0,
            "a walk without deployments pursues nothing"
        );
        by_pursuer += b.captures_by_pursuer;
        walked += total_distance(&w);
        deployed_walked += total_distance(&b);
        stood += total_distance(&run(&still, seed).0);
    }
    assert!(by_pursuer > 0, "deployments on top of the walk pursue");
    assert!(
        deployed_walked > 10.0 * stood,
        "idle walkers move: {deployed_walked:.0} m against {stood:.0} m standing"
    );
    assert!(walked > 10.0 * stood, "{walked:.0} m against {stood:.0} m");
    assert_ne!(
        run(&both, 1).0,
        run(&both, 2).0,
        "another seed, another walk"
    );
}

#[test]
fn idle_speed_slows_idle_sensors_only_to_its_fraction() {
    let full = figure2_with("strategy = \"random_walk\"").unwrap();
    let slow = figure2_with("strategy = \"random_walk\"\nidle_speed = 0.3").unwrap();
    let duration = slow.game.duration;
    for seed in 1..=3 {
        let (f, _) = run(&full, seed);
        let (s, _) = run(&slow, seed);
        for (j, sensor) in slow.world.sensors.iter().enumerate() {
            let cap = 0.3 * sensor.speed as f64 * duration;
            let d = s.distance_per_sensor[j];
            assert!(
                d > 0.0 && d <= cap + 1e-6,
                "seed {seed} sensor {j}: {d} m, cap {cap} m"
            );
        }
        let ratio = total_distance(&s) / total_distance(&f);
        assert!(
            (0.2..0.45).contains(&ratio),
            "seed {seed}: slowed walk covers {ratio:.2} of the full-speed one"
        );
    }
}

/// A state record: its time, and each sensor's mode and position.
type StateRecord = (f64, Vec<(String, [f64; 2])>);

/// Every state record of `s` run on `seed`.
fn states(s: &Scenario, seed: u64) -> Vec<StateRecord> {
    let (_, trace) = run(s, seed);
    let text = String::from_utf8(trace).unwrap();
    let mut out = Vec::new();
    for line in text.lines() {
        let record: serde_json::Value = serde_json::from_str(line).unwrap();
        if record["type"] != "state" {
            continue;
        }
        let sensors = record["sensors"].as_array().unwrap().iter();
        let sensors = sensors.map(|a| {
            let p = &a["position"];
            let xy = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()];
            (a["mode"].as_str().unwrap().to_string(), xy)
        });
        out.push((record["t"].as_f64().unwrap(), sensors.collect()));
    }
    out
}

#[test]
fn idle_speed_leaves_deployed_sensors_at_full_speed() {
    // A state record every step, so each step's displacement can be read.
    let text = FIGURE2.replace("state_interval = 5.0", "state_interval = 0.5");
    let line = FIGURE2
        .lines()
        .find(|l| l.starts_with(PRESET_LINE))
        .unwrap();
    let text = text.replace(line, "idle = \"waypoint\"\nidle_speed = 0.1");
    let s = Scenario::from_toml_str(&text, "figure2").unwrap();
    let speeds: Vec<f64> = s.world.sensors.iter().map(|x| x.speed as f64).collect();
    let (mut idle_steps, mut fastest_deployed) = (0, 0.0f64);
    for seed in 1..=2 {
        let records = states(&s, seed);
        for pair in records.windows(2) {
            let ((t0, before), (t1, after)) = (&pair[0], &pair[1]);
            for (j, ((m0, p0), (m1, p1))) in before.iter().zip(after).enumerate() {
                let step = (p1[0] - p0[0]).hypot(p1[1] - p0[1]) / (t1 - t0) / speeds[j];
                if m0 == "sensing" && m1 == "sensing" {
                    idle_steps += 1;
                    assert!(
                        step <= 0.1 + 1e-4,
                        "seed {seed} t {t1}: idle sensor {j} at {step:.3} v"
                    );
                } else if m0 == m1 && (m0 == "pursuing" || m0 == "investigating") {
                    fastest_deployed = fastest_deployed.max(step);
                }
            }
        }
    }
    assert!(idle_steps > 1000, "{idle_steps} idle steps seen");
    assert!(
        fastest_deployed > 0.5,
        "deployed sensors reach {fastest_deployed:.2} of their speed at the most"
    );
}

#[test]
fn climbers_move_and_the_run_is_seeded() {
    let climb = figure2_with("idle = \"climb\"").unwrap();
    assert_eq!(climb.game.strategy_label(), "reward+climb");
    let still = figure2_with("").unwrap();
    let (mut climbed, mut stood) = (0.0, 0.0);
    for seed in 1..=3 {
        let (c, tc) = run(&climb, seed);
        let (again, tagain) = run(&climb, seed);
        assert_eq!(c, again, "seed {seed}");
        assert!(tc == tagain, "seed {seed}: traces differ");
        climbed += total_distance(&c);
        stood += total_distance(&run(&still, seed).0);
    }
    assert!(
        climbed > stood,
        "idle climbers move: {climbed:.0} m against {stood:.0} m"
    );
    // Without deployments, climbing is a baseline of its own name.
    let alone = figure2_with("deploy = false\nidle = \"climb\"").unwrap();
    assert_eq!(alone.game.strategy_label(), "climb");
    assert_eq!(run(&alone, 1).0.pursuits, 0);
}
