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
    assert!(matches!(e, ScenarioError::Syntax { .. }));
    assert_mentions(&msg, &["bad.toml", "colour", "line 6", "column 1"]);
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
    assert_mentions(&msg, &["tracks[0].detections[1].t", "increasing time"]);
}

#[test]
fn track_at_a_single_point() {
    let (_, msg) = err(&with("position = [22.0, 15.0]", "position = [20.0, 5.0]"));
    assert_mentions(&msg, &["tracks[0].detections", "one point"]);
}

#[test]
fn missing_file() {
    let e = Scenario::load(std::path::Path::new("/nonexistent/s.toml")).unwrap_err();
    assert_mentions(
        &e.to_string(),
        &["cannot read scenario", "/nonexistent/s.toml"],
    );
}
