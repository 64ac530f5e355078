//! Every kind of bad scenario gets its own clear error naming the field.

use marcopolo::world::{PolygonError, Scenario, ScenarioError};

const GOOD: &str = r#"
[area]
polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]
[grid]
cell = 2.0
[coverage]
k = 3
epsilon = 0.2
n_theta = 360
n_rho = 1024
min_area_coverage = 0.0
[[obstacles]]
polygon = [[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]]
[[comm_zones]]
polygon = [[70.0, 70.0], [90.0, 70.0], [90.0, 90.0], [70.0, 90.0]]
[[sensors]]
kind = "ugv"
position = [10.0, 10.0]
radius = 8.0
speed = 2.0
[[sensors]]
kind = "uav"
position = [50.0, 50.0]
radius = 15.0
speed = 5.0
[[tracks]]
target = 1
detections = [{ t = 0.0, position = [20.0, 5.0], sensor = 0 }, { t = 10.0, position = [22.0, 15.0], sensor = 1 }]
"#;

fn with(from: &str, to: &str) -> String {
    assert!(
        GOOD.contains(from),
        "test bug: {from:?} not in the base scenario"
    );
    GOOD.replacen(from, to, 1)
}

fn err(text: &str) -> (ScenarioError, String) {
    let e = Scenario::from_toml_str(text, "bad.toml").expect_err("scenario should be rejected");
    let msg = e.to_string();
    (e, msg)
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} does not mention {p:?}");
    }
}

#[test]
fn the_base_scenario_is_valid() {
    let s = Scenario::from_toml_str(GOOD, "good.toml").unwrap();
    assert_eq!(s.world.sensors.len(), 2);
    assert_eq!(s.world.tracks[0].detections.len(), 2);
}

#[test]
fn unknown_key_names_key_file_line_and_column() {
    let (e, msg) = err(&with("cell = 2.0", "cell = 2.0\ncolour = \"red\""));
    // The file's name travels in the error, not in its message: the caller
    // names the file in its context (`invalid scenario bad.toml: …`).
    assert!(matches!(e, ScenarioError::Syntax { ref origin, .. } if origin == "bad.toml"));
    assert_mentions(&msg, &["colour", "line 6", "column 1"]);
    assert!(!msg.contains("bad.toml"), "{msg}");
}

#[test]
fn unknown_table_is_rejected() {
    let (_, msg) = err(&format!("{GOOD}\n[weather]\nrain = true\n"));
    assert_mentions(&msg, &["weather", "line"]);
}

#[test]
fn nan_coordinate() {
    let (e, msg) = err(&with("position = [10.0, 10.0]", "position = [nan, 10.0]"));
    assert!(matches!(e, ScenarioError::NonFinite { .. }));
    assert_mentions(&msg, &["sensors[0].position.x", "not a finite number"]);
}

#[test]
fn infinite_coordinate() {
    let (_, msg) = err(&with("[100.0, 100.0]", "[inf, 100.0]"));
    assert_mentions(&msg, &["area.polygon[2].x", "inf"]);
}

#[test]
fn absurd_coordinate() {
    let (_, msg) = err(&with("[100.0, 100.0]", "[1e9, 100.0]"));
    assert_mentions(&msg, &["area.polygon[2].x", "±1e6"]);
}

#[test]
fn zero_cell_size() {
    let (e, msg) = err(&with("cell = 2.0", "cell = 0.0"));
    assert!(matches!(e, ScenarioError::NonPositive { .. }));
    assert_mentions(&msg, &["grid.cell", "greater than 0"]);
}

#[test]
fn negative_radius() {
    let (_, msg) = err(&with("radius = 8.0", "radius = -8.0"));
    assert_mentions(&msg, &["sensors[0].radius", "greater than 0", "-8"]);
}

#[test]
fn zero_speed() {
    let (_, msg) = err(&with("speed = 2.0", "speed = 0"));
    assert_mentions(&msg, &["sensors[0].speed", "greater than 0"]);
}

#[test]
fn self_intersecting_area() {
    let (e, msg) = err(&with(
        "polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]",
        "polygon = [[0.0, 0.0], [100.0, 100.0], [100.0, 0.0], [0.0, 100.0]]",
    ));
    assert!(matches!(
        e,
        ScenarioError::Polygon {
            source: PolygonError::SelfIntersecting(..),
            ..
        }
    ));
    assert_mentions(&msg, &["area.polygon", "self-intersecting"]);
}

#[test]
fn area_with_too_few_vertices() {
    let (_, msg) = err(&with(
        "polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]",
        "polygon = [[0.0, 0.0], [100.0, 0.0]]",
    ));
    assert_mentions(&msg, &["area.polygon", "at least 3 vertices"]);
}

#[test]
fn non_convex_obstacle() {
    let (e, msg) = err(&with(
        "polygon = [[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]]",
        "polygon = [[40.0, 40.0], [60.0, 40.0], [50.0, 45.0], [60.0, 60.0], [40.0, 60.0]]",
    ));
    assert!(matches!(
        e,
        ScenarioError::Polygon {
            source: PolygonError::NonConvex(2),
            ..
        }
    ));
    assert_mentions(&msg, &["obstacles[0].polygon", "not convex", "vertex 2"]);
}

#[test]
fn obstacle_outside_the_area() {
    let (_, msg) = err(&with(
        "[60.0, 40.0], [60.0, 60.0]",
        "[160.0, 40.0], [160.0, 60.0]",
    ));
    assert_mentions(&msg, &["obstacles[0].polygon", "outside the area"]);
}

#[test]
fn self_intersecting_zone() {
    let (_, msg) = err(&with(
        "[[70.0, 70.0], [90.0, 70.0], [90.0, 90.0], [70.0, 90.0]]",
        "[[70.0, 70.0], [90.0, 90.0], [90.0, 70.0], [70.0, 90.0]]",
    ));
    assert_mentions(&msg, &["comm_zones[0].polygon", "self-intersecting"]);
}

#[test]
fn sensor_outside_the_area() {
    let (e, msg) = err(&with("position = [10.0, 10.0]", "position = [-10.0, 10.0]"));
    assert!(matches!(e, ScenarioError::SensorOutsideArea { .. }));
    assert_mentions(&msg, &["sensors[0].position", "outside the area"]);
}

#[test]
fn ugv_inside_an_obstacle() {
    let (e, msg) = err(&with("position = [10.0, 10.0]", "position = [50.0, 45.0]"));
    assert!(matches!(e, ScenarioError::SensorBlocked { .. }));
    assert_mentions(&msg, &["sensors[0].position", "ugv", "obstacles[0]"]);
}

#[test]
fn uav_inside_a_zone() {
    let (_, msg) = err(&with("position = [50.0, 50.0]", "position = [80.0, 80.0]"));
    assert_mentions(&msg, &["sensors[1].position", "uav", "comm_zones[0]"]);
}

#[test]
fn uav_over_an_obstacle_is_fine() {
    // The base scenario already has the UAV at (50, 50), inside obstacle 0.
    assert!(Scenario::from_toml_str(GOOD, "good.toml").is_ok());
}

#[test]
fn unknown_sensor_kind() {
    let (_, msg) = err(&with("kind = \"ugv\"", "kind = \"boat\""));
    assert_mentions(&msg, &["boat", "line"]);
}

#[test]
fn k_below_one() {
    let (e, msg) = err(&with("k = 3", "k = 0"));
    assert!(matches!(e, ScenarioError::OutOfRange { .. }));
    assert_mentions(&msg, &["coverage.k", "k >= 1"]);
}

#[test]
fn n_theta_zero() {
    let (_, msg) = err(&with("n_theta = 360", "n_theta = 0"));
    assert_mentions(&msg, &["coverage.n_theta", "0 is out of range"]);
}

#[test]
fn n_rho_zero() {
    let (_, msg) = err(&with("n_rho = 1024", "n_rho = 0"));
    assert_mentions(&msg, &["coverage.n_rho", "0 is out of range"]);
}

#[test]
fn epsilon_outside_zero_one() {
    let (_, msg) = err(&with("epsilon = 0.2", "epsilon = 1.5"));
    assert_mentions(&msg, &["coverage.epsilon", "between 0 and 1"]);
}

#[test]
fn min_area_coverage_above_one() {
    let (_, msg) = err(&with("min_area_coverage = 0.0", "min_area_coverage = 2.0"));
    assert_mentions(&msg, &["coverage.min_area_coverage"]);
}

#[test]
fn grid_too_large_is_refused_before_allocating() {
    let (e, msg) = err(&with("cell = 2.0", "cell = 0.0001"));
    assert!(matches!(e, ScenarioError::GridTooLarge { .. }));
    // 1e6 × 1e6 cells: the message gives the size and the limit.
    assert_mentions(
        &msg,
        &["grid.cell", "1000000 x 1000000", "MiB", "max_memory_mib"],
    );
}

#[test]
fn a_line_space_too_large_is_refused_before_allocating() {
    let text =
        with("n_theta = 360", "n_theta = 65536").replacen("n_rho = 1024", "n_rho = 65536", 1);
    let (e, msg) = err(&text);
    assert!(
        matches!(e, ScenarioError::LineSpaceTooLarge { .. }),
        "{e:?}"
    );
    assert_eq!(e.field(), "coverage.n_rho");
    assert_mentions(&msg, &["65536 x 65536", "MiB", "max_memory_mib"]);
    // The default line space fits the default budget.
    assert!(Scenario::from_toml_str(GOOD, "good").is_ok());
}

#[test]
fn no_sensors() {
    let text = GOOD.split("[[sensors]]").next().unwrap().to_string();
    let (e, msg) = err(&text);
    assert!(matches!(e, ScenarioError::NoSensors));
    assert_mentions(&msg, &["no sensors"]);
}

#[test]
fn track_with_one_detection() {
    let (_, msg) = err(&with(
        ", { t = 10.0, position = [22.0, 15.0], sensor = 1 }",
        "",
    ));
    assert_mentions(&msg, &["tracks[0].detections", "at least 2 detections"]);
}

#[test]
fn track_with_unknown_sensor() {
    let (_, msg) = err(&with("sensor = 1 }", "sensor = 9 }"));
    assert_mentions(
        &msg,
        &["tracks[0].detections[1].sensor", "unknown sensor id 9"],
    );
}

#[test]
fn track_with_a_repeated_sensor() {
    let (_, msg) = err(&with("sensor = 1 }", "sensor = 0 }"));
    assert_mentions(
        &msg,
        &["tracks[0].detections[1].sensor", "at most one detection"],
    );
}

#[test]
fn track_out_of_time_order() {
    let (_, msg) = err(&with("t = 10.0", "t = -1.0"));
    assert_mentions(&msg, &["tracks[0].detections[1].t", "time order"]);
}

#[test]
fn track_at_a_single_point() {
    let (_, msg) = err(&with("position = [22.0, 15.0]", "position = [20.0, 5.0]"));
    assert_mentions(&msg, &["tracks[0].detections", "one point"]);
}

#[test]
fn missing_file() {
    let e = Scenario::load(std::path::Path::new("/nonexistent/s.toml")).unwrap_err();
    assert!(
        matches!(&e, ScenarioError::Read { path, .. } if path.ends_with("s.toml")),
        "{e:?}"
    );
    // The reason once (it is no `source()` as well), the path left to the caller.
    let msg = e.to_string();
    assert_mentions(&msg, &["cannot read the file"]);
    assert!(!msg.contains("/nonexistent/s.toml"), "{msg}");
    assert!(std::error::Error::source(&e).is_none());
}

/// Counts `needle` in `haystack`, for "names it exactly once".
fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

#[test]
fn every_error_names_its_field_once_and_problem_leaves_it_out() {
    let cases = [
        (with("cell = 2.0", "cell = -1.0"), "grid.cell"),
        (with("cell = 2.0", "cell = 0.001"), "grid.cell"),
        (
            with("position = [50.0, 50.0]", "position = [nan, 50.0]"),
            "sensors[1].position.x",
        ),
        (
            with("[100.0, 100.0], [0.0", "[100.0, inf], [0.0"),
            "area.polygon[2].y",
        ),
        (with("n_rho = 1024", "n_rho = 0"), "coverage.n_rho"),
    ];
    for (text, field) in &cases {
        let (e, msg) = err(text);
        assert_eq!(e.field(), *field);
        assert_eq!(count(&msg, field), 1, "{msg}");
        assert_eq!(msg, format!("{field}: {}", e.problem()));
        assert_eq!(count(&e.problem(), field), 0, "{}", e.problem());
    }
    // A polygon's own error is part of the message, once: it is not also
    // the error's `source()`, which a chain printer would repeat.
    let (e, msg) = err(&with(
        "polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]",
        "polygon = [[0.0, 0.0], [100.0, 100.0], [100.0, 0.0], [0.0, 100.0]]",
    ));
    assert_eq!(count(&msg, "area.polygon"), 1, "{msg}");
    assert_eq!(count(&msg, "self-intersecting"), 1, "{msg}");
    assert!(std::error::Error::source(&e).is_none());
}

// ---- where targets enter ------------------------------------------------------

#[test]
fn an_obstacle_equal_to_the_area_leaves_targets_nowhere_to_enter() {
    let area = "[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [0.0, 100.0]]";
    // UAVs only: a UGV could not stand anywhere.
    let text = with(
        "polygon = [[40.0, 40.0], [60.0, 40.0], [60.0, 60.0], [40.0, 60.0]]",
        &format!("polygon = {area}"),
    )
    .replace("kind = \"ugv\"", "kind = \"uav\"");
    let (e, msg) = err(&text);
    assert!(
        matches!(e, ScenarioError::NoEntry { count: 10, .. }),
        "{e:?}"
    );
    assert_eq!(e.field(), "targets");
    assert_mentions(&msg, &["targets", "boundary", "enter", "targets.count = 0"]);
    // Without targets the same world is fine.
    let s = Scenario::from_toml_str(&format!("{text}\n[targets]\ncount = 0\n"), "ok").unwrap();
    assert!(s.targets.entry.is_empty());
}

#[test]
fn an_area_thinner_than_the_entry_offset_is_refused_with_targets() {
    let text = r#"
[area]
polygon = [[0.0, 0.0], [100.0, 0.0], [50.0, 0.01]]
[grid]
cell = 1.0
[coverage]
n_theta = 16
n_rho = 32
[[sensors]]
kind = "uav"
position = [50.0, 0.004]
radius = 5.0
speed = 2.0
[targets]
count = 3
"#;
    // A sliver 1 cm high: its inradius is below δ = 0.025 m.
    let (e, msg) = err(text);
    assert!(
        matches!(e, ScenarioError::NoEntry { count: 3, .. }),
        "{e:?}"
    );
    assert_mentions(&msg, &["targets", "0.025 m inward"]);
    // A strip as thin has its two short ends to enter by (along the strip).
    let strip = text.replace(
        "[[0.0, 0.0], [100.0, 0.0], [50.0, 0.01]]",
        "[[0.0, 0.0], [100.0, 0.0], [100.0, 0.01], [0.0, 0.01]]",
    );
    let s = Scenario::from_toml_str(&strip, "strip").unwrap();
    let ends: Vec<usize> = s.targets.entry.stretches().iter().map(|x| x.edge).collect();
    assert_eq!(ends, [1, 3]);
}

#[test]
fn the_validated_scenario_carries_its_entry_stretches() {
    let s = Scenario::from_toml_str(GOOD, "good").unwrap();
    let entry = &s.targets.entry;
    assert_eq!(entry.stretches().len(), 4);
    assert!((entry.total_length() - 400.0).abs() < 1e-6);
    // δ = diagonal / 4000.
    assert!((entry.offset() - 100.0 * 2f64.sqrt() / 4000.0).abs() < 1e-12);
}

// ---- values that only break in f32 ------------------------------------------

#[test]
fn epsilon_that_rounds_to_one_in_f32_is_refused() {
    let (e, msg) = err(&with("epsilon = 0.2", "epsilon = 0.99999999"));
    assert_eq!(e.field(), "coverage.epsilon");
    assert_mentions(&msg, &["coverage.epsilon", "f32"]);
    let (e, _) = err(&with("epsilon = 0.2", "epsilon = 1e-50"));
    assert_eq!(e.field(), "coverage.epsilon");
    // The largest f32 below 1 is fine, and so is its default β (< π/2).
    let s = Scenario::from_toml_str(&with("epsilon = 0.2", "epsilon = 0.9999999"), "ok").unwrap();
    assert!(s.coverage.cone.half_angle < std::f32::consts::FRAC_PI_2);
    assert!(s.coverage.cone.half_angle.tan() > 0.0);
}

#[test]
fn a_half_angle_that_rounds_to_ninety_degrees_in_f32_is_refused() {
    let base = with(
        "min_area_coverage = 0.0",
        "min_area_coverage = 0.0\nctarget_half_angle_deg = HALF",
    );
    for bad in ["89.999999999", "1e-50", "90.0"] {
        let (e, msg) = err(&base.replace("HALF", bad));
        assert_eq!(e.field(), "coverage.ctarget_half_angle_deg", "{bad}");
        assert_mentions(&msg, &["between 0 and 90"]);
    }
    let s = Scenario::from_toml_str(&base.replace("HALF", "89.99"), "ok").unwrap();
    assert!(s.coverage.cone.half_angle.tan() > 0.0);
}

#[test]
fn positive_values_that_vanish_in_f32_are_refused_by_name() {
    for (from, to, field) in [
        ("radius = 8.0", "radius = 1e-50", "sensors[0].radius"),
        ("speed = 5.0", "speed = 1e-45", "sensors[1].speed"),
        ("cell = 2.0", "cell = 1e-40", "grid.cell"),
    ] {
        let (e, msg) = err(&with(from, to));
        assert_eq!(e.field(), field);
        assert_mentions(&msg, &[field, "single precision"]);
    }
    for (section, key) in [
        ("pursuit", "capture_radius"),
        ("reward", "w_d"),
        ("investigation", "sweep_timeout"),
        ("game", "comm_range"),
        ("game", "dt"),
        ("targets", "mean_interarrival"),
    ] {
        let (e, msg) = err(&format!("{GOOD}\n[{section}]\n{key} = 1e-50\n"));
        let field = format!("{section}.{key}");
        assert_eq!(e.field(), field);
        assert_mentions(&msg, &[&field, "single precision"]);
    }
    let (e, _) = err(&format!("{GOOD}\n[targets]\nspeed = [1e-50, 1.0]\n"));
    assert_eq!(e.field(), "targets.speed[0]");
}

#[test]
fn values_that_overflow_f32_are_refused_by_name() {
    for (section, key) in [
        ("grid", "inflation"),
        ("noise", "position"),
        ("noise", "velocity"),
        ("game", "min_separation"),
        ("reward", "w_r"),
    ] {
        let text = if section == "grid" {
            with("cell = 2.0", "cell = 2.0\ninflation = 1e300")
        } else {
            format!("{GOOD}\n[{section}]\n{key} = 1e300\n")
        };
        let (e, msg) = err(&text);
        let field = format!("{section}.{key}");
        assert_eq!(e.field(), field);
        assert!(matches!(e, ScenarioError::OutOfRange { .. }), "{e:?}");
        assert_mentions(&msg, &[&field, "f32"]);
    }
    let (e, _) = err(&with(
        "min_area_coverage = 0.0",
        "min_area_coverage = 0.0\nheading_prior = { direction_deg = 1e300, spread_deg = 10.0 }",
    ));
    assert_eq!(e.field(), "coverage.heading_prior.direction_deg");
    let (e, _) = err(&with(
        "min_area_coverage = 0.0",
        "min_area_coverage = 0.0\nheading_prior = { direction_deg = 0.0, spread_deg = 1e-50 }",
    ));
    assert_eq!(e.field(), "coverage.heading_prior.spread_deg");
}

#[test]
fn two_sensors_may_detect_a_target_at_one_instant() {
    // The game makes such tracks when two discs are entered in one step.
    let text = with("t = 10.0", "t = 0.0");
    let s = marcopolo::world::Scenario::from_toml_str(&text, "same instant").unwrap();
    assert_eq!(s.world.tracks[0].detections[1].t, 0.0);
}
