//! Random valid scenarios, each run for a short game: none may panic, return
//! an error or take more than a few seconds (a hang guard, not a benchmark).
//!
//! The generator writes scenario TOML (so the file format's own validation
//! runs) from fixed ChaCha8 seeds: star-shaped areas (sorted angles, so simple
//! by construction), rectangles and thin strips; convex obstacles touching
//! the boundary, some covering most of the area or all of it; comm-poor
//! zones; 1–30 sensors of both kinds, some right next to an obstacle (in a
//! blocked cell); big and tiny cells (at most 40k of them); every strategy,
//! both pursuits and capture rules, k from 1 to 4, coarse line spaces, short
//! games with a few quick targets. A scenario the validator refuses must be
//! refused with a `ScenarioError` naming a field, and most must be valid.
//!
//! Also the regression tests of the entry points: a boundary fully covered
//! by an obstacle used to hang `sim` (an endless search for an entry point).

use marcopolo::fields::cpu::CpuBackend;
use marcopolo::game::target::TargetMode;
use marcopolo::game::Game;
use marcopolo::world::{Polygon, Scenario, SensorKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

/// The hang guard: one generated game may take this long.
const CASE_LIMIT: Duration = Duration::from_secs(5);

/// Most cells a generated grid may have.
const MAX_CELLS: f64 = 40_000.0;

/// Most cells × sensors: a field set costs about that many cell updates per
/// line angle, so this bounds a game's time as well.
const CELL_SENSORS: f64 = 200_000.0;

type P = [f64; 2];

fn v2(p: P) -> glam::Vec2 {
    glam::Vec2::new(p[0] as f32, p[1] as f32)
}

fn poly(ps: &[P]) -> Option<Polygon> {
    Polygon::new(ps.iter().copied().map(v2).collect()).ok()
}

fn toml_points(ps: &[P]) -> String {
    let inner: Vec<String> = ps
        .iter()
        .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
        .collect();
    format!("[{}]", inner.join(", "))
}

fn lerp(a: P, b: P, t: f64) -> P {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// What kind of area a case has.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Star,
    Rectangle,
    Strip,
}

/// The area's vertices (counter-clockwise) and a point it is star-shaped
/// about (every fan triangle (centre, v_i, v_i+1) lies inside).
fn area(rng: &mut ChaCha8Rng, shape: Shape) -> (Vec<P>, P) {
    let origin = [
        rng.random_range(-500.0..500.0f64).round(),
        rng.random_range(-500.0..500.0f64).round(),
    ];
    match shape {
        Shape::Star => {
            let n = rng.random_range(3..=12);
            let scale = rng.random_range(15.0..200.0);
            // Sorted, distinct angles: a star-shaped, hence simple, polygon.
            let mut angles: Vec<f64> = (0..n)
                .map(|i| (i as f64 + rng.random_range(0.1..0.9)) * std::f64::consts::TAU / n as f64)
                .collect();
            angles.sort_by(f64::total_cmp);
            let vs = angles
                .iter()
                .map(|a| {
                    let r = scale * rng.random_range(0.35..1.0);
                    [origin[0] + r * a.cos(), origin[1] + r * a.sin()]
                })
                .collect();
            (vs, origin)
        }
        Shape::Rectangle | Shape::Strip => {
            let w = rng.random_range(10.0..250.0f64);
            let h = if shape == Shape::Strip {
                // Strips from a few centimetres up to a couple of metres.
                10f64.powf(rng.random_range(-1.7..0.3))
            } else {
                rng.random_range(10.0..250.0)
            };
            let (w, h) = if rng.random_bool(0.5) { (w, h) } else { (h, w) };
            let [x, y] = origin;
            (
                vec![[x, y], [x + w, y], [x + w, y + h], [x, y + h]],
                [x + w / 2.0, y + h / 2.0],
            )
        }
    }
}

/// Convex obstacles inside the area: fan triangles (touching the boundary
/// along a whole edge), parts of them, rectangles flush with a rectangle's
/// side, one covering most (or all) of a rectangle, and small free ones.
fn obstacles(
    rng: &mut ChaCha8Rng,
    shape: Shape,
    vs: &[P],
    centre: P,
    area: &Polygon,
) -> Vec<Vec<P>> {
    let n = vs.len();
    let mut out = Vec::new();
    let count = rng.random_range(0..=4);
    for _ in 0..count {
        let i = rng.random_range(0..n);
        let (a, b) = (vs[i], vs[(i + 1) % n]);
        let pick = rng.random_range(0..5);
        let candidate: Vec<P> = match (shape, pick) {
            // A whole fan triangle: blocks the edge a-b entirely.
            (Shape::Star, 0) => vec![centre, a, b],
            // Part of one, on the edge: touches the boundary over [t0, t1].
            (Shape::Star, 1) | (Shape::Star, 2) => {
                let t0: f64 = rng.random_range(0.0..0.6);
                let t1 = t0 + rng.random_range(0.1..0.4);
                let depth = rng.random_range(0.1..0.9);
                vec![
                    lerp(a, b, t0),
                    lerp(a, b, t1.min(1.0)),
                    lerp(lerp(a, b, 0.5 * (t0 + t1.min(1.0))), centre, depth),
                ]
            }
            // Most of a rectangle, flush with one to three sides, or all of it.
            (Shape::Rectangle | Shape::Strip, 0) => {
                let [x0, y0] = vs[0];
                let [x1, y1] = vs[2];
                let f = |lo: f64, hi: f64, rng: &mut ChaCha8Rng| {
                    if rng.random_bool(0.5) {
                        lo
                    } else {
                        lo + (hi - lo) * rng.random_range(0.0..0.3)
                    }
                };
                let (ax, ay) = (f(x0, x1, rng), f(y0, y1, rng));
                let (bx, by) = (f(x1, x0, rng), f(y1, y0, rng));
                vec![[ax, ay], [bx, ay], [bx, by], [ax, by]]
            }
            // A rectangle flush with one side.
            (Shape::Rectangle | Shape::Strip, 1) | (Shape::Rectangle | Shape::Strip, 2) => {
                let t0: f64 = rng.random_range(0.0..0.8);
                let t1 = (t0 + rng.random_range(0.05..0.3)).min(1.0);
                let depth = rng.random_range(0.05..0.6);
                let (p, q) = (lerp(a, b, t0), lerp(a, b, t1));
                let inward = lerp(lerp(a, b, 0.5 * (t0 + t1)), centre, depth);
                let d = [
                    inward[0] - lerp(a, b, 0.5 * (t0 + t1))[0],
                    inward[1] - lerp(a, b, 0.5 * (t0 + t1))[1],
                ];
                vec![p, q, [q[0] + d[0], q[1] + d[1]], [p[0] + d[0], p[1] + d[1]]]
            }
            // A small triangle somewhere inside.
            _ => {
                let c = lerp(
                    centre,
                    lerp(a, b, rng.random_range(0.2..0.8)),
                    rng.random_range(0.1..0.7),
                );
                let s = rng.random_range(1.0..15.0);
                vec![c, [c[0] + s, c[1]], [c[0], c[1] + s]]
            }
        };
        // Keep what the validator would: convex, vertices inside the area.
        if let Ok(p) = Polygon::new_convex(candidate.iter().copied().map(v2).collect()) {
            if p.vertices()
                .iter()
                .all(|v| area.contains(*v) || area.boundary_distance(*v) <= 1e-5)
            {
                out.push(candidate);
            }
        }
    }
    out
}

/// Comm-poor zones: a couple of small rectangles anywhere near the area.
fn zones(rng: &mut ChaCha8Rng, lo: P, hi: P) -> Vec<Vec<P>> {
    let count = rng.random_range(0..=2);
    (0..count)
        .map(|_| {
            let x = rng.random_range(lo[0]..hi[0].max(lo[0] + 1.0));
            let y = rng.random_range(lo[1]..hi[1].max(lo[1] + 1.0));
            let w = rng.random_range(1.0..30.0);
            let h = rng.random_range(1.0..30.0);
            vec![[x, y], [x + w, y], [x + w, y + h], [x, y + h]]
        })
        .collect()
}

/// One random scenario as TOML text.
fn scenario_text(seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let shape = match rng.random_range(0..10) {
        0..=5 => Shape::Star,
        6..=8 => Shape::Rectangle,
        _ => Shape::Strip,
    };
    let (vs, centre) = area(&mut rng, shape);
    let area_poly = poly(&vs).expect("generated areas are simple");
    let (lo, hi) = area_poly.bounds();
    let (lo, hi) = ([lo.x as f64, lo.y as f64], [hi.x as f64, hi.y as f64]);
    let size = [hi[0] - lo[0], hi[1] - lo[1]];
    let obstacles = obstacles(&mut rng, shape, &vs, centre, &area_poly);
    let obstacle_polys: Vec<Polygon> = obstacles.iter().filter_map(|o| poly(o)).collect();
    let zones = zones(&mut rng, lo, hi);
    let zone_polys: Vec<Polygon> = zones.iter().filter_map(|z| poly(z)).collect();

    let n_sensors = if rng.random_bool(0.3) {
        rng.random_range(1..=3)
    } else {
        rng.random_range(1..=30)
    };
    // Grid: from a few dozen cells to 40k, log-uniform, and at most
    // CELL_SENSORS cells × sensors (a field costs about that).
    let max_cells = MAX_CELLS.min(CELL_SENSORS / n_sensors as f64);
    let bbox_area = size[0] * size[1];
    let cells = 10f64.powf(rng.random_range(1.7..max_cells.log10()));
    let mut cell = (bbox_area / cells).sqrt();
    // Thin strips: a cell no wider than the strip now and then.
    if shape == Shape::Strip && rng.random_bool(0.5) {
        cell = size[0].min(size[1]) * rng.random_range(0.5..2.0);
    }
    while (size[0] / cell).ceil() * (size[1] / cell).ceil() > max_cells {
        cell *= 1.25;
    }
    let inflation = if rng.random_bool(0.2) {
        cell * rng.random_range(0.1..1.0)
    } else {
        0.0
    };
    let extent = size[0].max(size[1]);

    // Sensors: random free points, some hugging an obstacle (in a blocked cell).
    let mut sensors: Vec<(SensorKind, P)> = Vec::new();
    let blocked = |kind: SensorKind, p: glam::Vec2| {
        !area_poly.contains(p)
            || zone_polys.iter().any(|z| z.contains(p))
            || (kind == SensorKind::Ugv && obstacle_polys.iter().any(|o| o.contains(p)))
    };
    let mut tries = 0;
    while sensors.len() < n_sensors && tries < 2000 {
        tries += 1;
        let kind = if rng.random_bool(0.5) {
            SensorKind::Ugv
        } else {
            SensorKind::Uav
        };
        let p = if !obstacles.is_empty() && rng.random_bool(0.25) {
            // Just outside an obstacle edge, by a hair to half a cell.
            let o = &obstacles[rng.random_range(0..obstacles.len())];
            let i = rng.random_range(0..o.len());
            let (a, b) = (o[i], o[(i + 1) % o.len()]);
            let m = lerp(a, b, rng.random_range(0.2..0.8));
            let op = poly(o);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-9);
            // The outward side is the one outside the obstacle.
            let away = rng.random_range(0.001..0.5) * cell.min(extent / 10.0);
            let left = [m[0] - dy / len * away, m[1] + dx / len * away];
            let right = [m[0] + dy / len * away, m[1] - dx / len * away];
            match op {
                Some(op) if op.contains(v2(left)) => right,
                _ => left,
            }
        } else {
            [
                rng.random_range(lo[0]..hi[0]),
                rng.random_range(lo[1]..hi[1]),
            ]
        };
        if !blocked(kind, v2(p)) {
            sensors.push((kind, p));
        }
    }
    if sensors.is_empty() {
        // Hard to place (a thin strip, say): one UAV at the centre of the box.
        sensors.push((
            SensorKind::Uav,
            [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
        ));
    }

    let mut t = String::new();
    let _ = writeln!(
        t,
        "# seed {seed}, {shape:?}\n[area]\npolygon = {}",
        toml_points(&vs)
    );
    let _ = writeln!(
        t,
        "[grid]\ncell = {cell:?}\ninflation = {inflation:?}\nmax_memory_mib = 512"
    );
    let k = rng.random_range(1..=4);
    let _ = writeln!(
        t,
        "[coverage]\nk = {k}\nepsilon = {:?}\nn_theta = {}\nn_rho = {}\nmin_area_coverage = {:?}\n\
         hypotheses = [{}, {}]",
        rng.random_range(0.05..0.5f64),
        rng.random_range(16..=64),
        rng.random_range(32..=128),
        if rng.random_bool(0.3) {
            rng.random_range(0.0..0.3f64)
        } else {
            0.0
        },
        rng.random_range(1..=9),
        rng.random_range(1..=17),
    );
    for o in &obstacles {
        let _ = writeln!(t, "[[obstacles]]\npolygon = {}", toml_points(o));
    }
    for z in &zones {
        let _ = writeln!(t, "[[comm_zones]]\npolygon = {}", toml_points(z));
    }
    for (kind, p) in &sensors {
        let (name, radius, speed) = match kind {
            SensorKind::Ugv => (
                "ugv",
                extent * rng.random_range(0.02..0.15),
                rng.random_range(1.0..3.0),
            ),
            SensorKind::Uav => (
                "uav",
                extent * rng.random_range(0.05..0.3),
                rng.random_range(2.0..8.0),
            ),
        };
        let _ = writeln!(
            t,
            "[[sensors]]\nkind = \"{name}\"\nposition = [{:?}, {:?}]\nradius = {radius:?}\nspeed = {speed:?}",
            p[0], p[1]
        );
    }
    // Now and then a track seen by sensors 0 and 1 (placement and the first
    // fields see it; the game starts its own).
    if sensors.len() >= 2 && rng.random_bool(0.2) {
        let mut inside = || loop {
            let p = [
                rng.random_range(lo[0]..hi[0]),
                rng.random_range(lo[1]..hi[1]),
            ];
            if area_poly.contains(v2(p)) {
                break p;
            }
        };
        let (a, b) = (inside(), inside());
        if a != b {
            let _ = writeln!(
                t,
                "[[tracks]]\ntarget = 100\ndetections = [{{ t = 0.0, position = [{:?}, {:?}], sensor = 0 }}, \
                 {{ t = 5.0, position = [{:?}, {:?}], sensor = 1 }}]",
                a[0], a[1], b[0], b[1]
            );
        }
    }
    let v_min = rng.random_range(0.2..1.0f64);
    let h_min = rng.random_range(1.0..10.0f64);
    let _ = writeln!(
        t,
        "[targets]\ncount = {}\nmean_interarrival = {:?}\nspeed = [{v_min:?}, {:?}]\n\
         heading_interval = [{h_min:?}, {:?}]",
        rng.random_range(1..=8),
        rng.random_range(0.5..8.0f64),
        v_min + rng.random_range(0.0..1.0),
        h_min + rng.random_range(0.0..20.0),
    );
    let strategy = ["reward", "static", "random_walk"][rng.random_range(0..3)];
    let few_cells = (size[0] / cell).ceil() * (size[1] / cell).ceil() <= 2500.0;
    let _ = writeln!(
        t,
        "[game]\nseed = {seed}\ndt = {:?}\nduration = {:?}\nmap_refresh = {:?}\n\
         state_interval = {:?}\ninitial_placement = {}\nstrategy = \"{strategy}\"\n\
         min_separation = {:?}\npursuit_timeout = {:?}",
        [0.5, 0.75, 1.0][rng.random_range(0..3)],
        rng.random_range(20.0..60.0f64).round(),
        rng.random_range(2.0..20.0f64),
        rng.random_range(1.0..10.0f64),
        few_cells && sensors.len() <= 6 && rng.random_bool(0.3),
        rng.random_range(0.0..2.0f64),
        rng.random_range(5.0..60.0f64),
    );
    if rng.random_bool(0.3) {
        let _ = writeln!(t, "comm_range = {:?}", extent * rng.random_range(0.1..1.0));
    }
    let _ = writeln!(
        t,
        "[noise]\nposition = {:?}\nvelocity = {:?}\ndetection = {:?}",
        rng.random_range(0.0..0.1f64),
        // Now and then a velocity noise far above the speed range's width.
        if rng.random_bool(0.2) {
            rng.random_range(0.2..2.0f64)
        } else {
            rng.random_range(0.0..0.05f64)
        },
        rng.random_range(0.0..0.5f64),
    );
    let _ = writeln!(
        t,
        "[pursuit]\nstrategy = \"{}\"\ncapture = \"{}\"\ncapture_radius = {:?}",
        ["paper", "intercept"][rng.random_range(0..2)],
        ["any", "observed"][rng.random_range(0..2)],
        rng.random_range(0.5..5.0f64),
    );
    let _ = writeln!(
        t,
        "[investigation]\nsweep_timeout = {:?}\nsweep_spacing = {:?}",
        rng.random_range(5.0..60.0f64),
        rng.random_range(0.5..2.0f64),
    );
    if rng.random_bool(0.3) {
        let _ = writeln!(
            t,
            "[reward]\nw_r = {:?}\nw_s = {:?}\nw_d = {:?}\nw_d_pursuit = {:?}",
            rng.random_range(0.0..2.0f64),
            rng.random_range(0.0..2.0f64),
            rng.random_range(0.01..0.5f64),
            rng.random_range(0.1..2.0f64),
        );
    }
    t
}

/// What happened to one case.
#[derive(Debug, Default)]
struct Tally {
    valid: u32,
    refused: Vec<String>,
    entered: u32,
    slowest: (Duration, u64),
    times: Vec<(Duration, u64)>,
}

/// Runs cases `seeds`: each valid scenario plays its game to the end.
fn run_cases(seeds: std::ops::Range<u64>) -> Tally {
    let mut tally = Tally::default();
    for seed in seeds {
        let text = scenario_text(seed);
        let started = Instant::now();
        let outcome = std::panic::catch_unwind(|| {
            let scenario = match Scenario::from_toml_str(&text, &format!("case {seed}")) {
                Ok(s) => s,
                Err(e) => return Err(e),
            };
            let mut backend = CpuBackend::new();
            let game = Game::new(&scenario, &mut backend, seed, None)
                .unwrap_or_else(|e| panic!("Game::new failed: {e}"));
            let (summary, _) = game
                .run()
                .unwrap_or_else(|e| panic!("the game failed: {e}"));
            Ok(summary)
        });
        let elapsed = started.elapsed();
        match outcome {
            Ok(Ok(summary)) => {
                tally.valid += 1;
                if summary.targets_entered > 0 {
                    tally.entered += 1;
                }
            }
            Ok(Err(e)) => {
                // A refusal must name the field it refuses.
                let field = e.field().to_string();
                assert!(
                    !field.is_empty() && e.to_string().contains(&field),
                    "case {seed}: refusal without its field: {e}\n{text}"
                );
                tally.refused.push(format!("{seed}: {e}"));
            }
            Err(panic) => {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                panic!("case {seed} panicked: {what}\n--- scenario ---\n{text}");
            }
        }
        assert!(
            elapsed < CASE_LIMIT,
            "case {seed} took {elapsed:?} (limit {CASE_LIMIT:?})\n--- scenario ---\n{text}"
        );
        tally.times.push((elapsed, seed));
        if elapsed > tally.slowest.0 {
            tally.slowest = (elapsed, seed);
        }
    }
    tally
}

fn check(seeds: std::ops::Range<u64>) {
    let n = seeds.end - seeds.start;
    let started = Instant::now();
    let tally = run_cases(seeds.clone());
    println!(
        "cases {seeds:?}: {} valid, {} refused, {} with targets entering, slowest {:?} \
         (case {}), all in {:?}",
        tally.valid,
        tally.refused.len(),
        tally.entered,
        tally.slowest.0,
        tally.slowest.1,
        started.elapsed()
    );
    for r in &tally.refused {
        println!("  refused {r}");
    }
    let mut times = tally.times.clone();
    times.sort();
    let top: Vec<String> = times
        .iter()
        .rev()
        .take(5)
        .map(|(d, s)| format!("{s}: {d:.2?}"))
        .collect();
    println!("  slowest cases: {}", top.join(", "));
    assert!(
        tally.valid as f64 >= 0.9 * n as f64,
        "only {} of {n} cases are valid: {:#?}",
        tally.valid,
        tally.refused
    );
    // The targets do come in: short interarrival times, boundaries mostly free.
    assert!(
        tally.entered as f64 >= 0.6 * tally.valid as f64,
        "targets entered in only {} of {} games",
        tally.entered,
        tally.valid
    );
}

// Six batches of 80 (480 cases), so the harness runs them side by side.
#[test]
fn random_scenarios_0_run_to_the_end() {
    check(0..80);
}

#[test]
fn random_scenarios_1_run_to_the_end() {
    check(80..160);
}

#[test]
fn random_scenarios_2_run_to_the_end() {
    check(160..240);
}

#[test]
fn random_scenarios_3_run_to_the_end() {
    check(240..320);
}

#[test]
fn random_scenarios_4_run_to_the_end() {
    check(320..400);
}

#[test]
fn random_scenarios_5_run_to_the_end() {
    check(400..480);
}

#[test]
fn the_generator_is_deterministic_and_makes_every_kind_of_case() {
    assert_eq!(scenario_text(7), scenario_text(7));
    let texts: Vec<String> = (0..480).map(scenario_text).collect();
    for needle in [
        "Star",
        "Rectangle",
        "Strip",
        "strategy = \"reward\"",
        "strategy = \"static\"",
        "strategy = \"random_walk\"",
        "strategy = \"paper\"",
        "strategy = \"intercept\"",
        "capture = \"any\"",
        "capture = \"observed\"",
        "k = 1\n",
        "k = 4\n",
        "[[obstacles]]",
        "[[comm_zones]]",
        "kind = \"ugv\"",
        "kind = \"uav\"",
        "initial_placement = true",
        "comm_range",
    ] {
        let hits = texts.iter().filter(|t| t.contains(needle)).count();
        assert!(hits >= 5, "{needle:?} in only {hits} cases");
    }
    let sensors = |t: &String| t.matches("[[sensors]]").count();
    assert!(texts.iter().any(|t| sensors(t) >= 25));
    assert!(texts.iter().any(|t| sensors(t) == 1));
}

/// More cases, by hand: `MARCOPOLO_CASES=5000 cargo test --test
/// random_scenarios many -- --ignored --nocapture` (cases from 1000 on, so
/// they are not the CI ones).
#[test]
#[ignore]
fn many_random_scenarios_run_to_the_end() {
    let n: u64 = std::env::var("MARCOPOLO_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5000);
    check(1000..1000 + n);
}

// ---- entry points: regressions ---------------------------------------------

const ROOM: &str = r#"
[area]
polygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0]]
[grid]
cell = 2.0
[coverage]
n_theta = 32
n_rho = 64
[[sensors]]
kind = "uav"
position = [50.0, 30.0]
radius = 15.0
speed = 5.0
[targets]
count = 6
mean_interarrival = 2.0
speed = [0.5, 1.0]
[game]
dt = 0.5
duration = 40.0
"#;

#[test]
fn an_obstacle_covering_the_whole_boundary_is_refused_not_a_hang() {
    let text = format!(
        "{ROOM}[[obstacles]]\npolygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0]]\n"
    );
    let e = Scenario::from_toml_str(&text, "covered").expect_err("no entry point");
    assert_eq!(e.field(), "targets", "{e}");
    // With no targets due the same world runs.
    let text = text.replace("count = 6", "count = 0");
    let s = Scenario::from_toml_str(&text, "covered").unwrap();
    let mut backend = CpuBackend::new();
    let (summary, _) = Game::new(&s, &mut backend, 1, None).unwrap().run().unwrap();
    assert_eq!(summary.targets_entered, 0);
}

#[test]
fn targets_enter_only_where_the_boundary_is_free() {
    // Obstacles flush with the boundary cover all of it but the east side's
    // middle third, x = 100, y ∈ [20, 40].
    let text = format!(
        "{ROOM}[[obstacles]]\npolygon = [[0.0, 0.0], [100.0, 0.0], [100.0, 20.0], [0.0, 20.0]]\n\
         [[obstacles]]\npolygon = [[0.0, 40.0], [100.0, 40.0], [100.0, 60.0], [0.0, 60.0]]\n\
         [[obstacles]]\npolygon = [[0.0, 20.0], [10.0, 20.0], [10.0, 40.0], [0.0, 40.0]]\n"
    );
    let s = Scenario::from_toml_str(&text, "one door").unwrap();
    let entry = &s.targets.entry;
    assert_eq!(entry.stretches().len(), 1);
    assert!((entry.total_length() - 20.0).abs() < 1e-3, "{entry:?}");
    let mut backend = CpuBackend::new();
    let mut game = Game::new(&s, &mut backend, 3, None).unwrap();
    let mut seen = std::collections::BTreeSet::new();
    while game.time() < 40.0 {
        game.step().unwrap();
        for t in game.targets() {
            if t.mode != TargetMode::Entering && seen.insert(t.id) {
                let p = t.trail.first().copied().unwrap_or(t.state.position);
                assert!(p.x > 99.0 && (20.0..=40.0).contains(&p.y), "entered at {p}");
                // Into S: a heading with a westward part (the door faces west).
                assert!(t.state.heading0.x < 0.0, "heading {}", t.state.heading0);
            }
        }
    }
    assert!(seen.len() >= 3, "only {} targets entered", seen.len());
}

#[test]
fn target_speeds_stay_in_range_under_heavy_velocity_noise() {
    let text = format!("{ROOM}[noise]\nvelocity = 0.3\n");
    let s = Scenario::from_toml_str(&text, "noisy").unwrap();
    let mut backend = CpuBackend::new();
    let mut game = Game::new(&s, &mut backend, 9, None).unwrap();
    let mut checked = 0;
    while game.time() < 40.0 {
        game.step().unwrap();
        for t in game.targets() {
            if matches!(t.mode, TargetMode::Active | TargetMode::AvoidingObstacles) {
                let v = t.state.velocity.length();
                assert!((0.5 - 1e-5..=1.0 + 1e-5).contains(&v), "speed {v}");
                assert!(t.state.velocity.dot(t.state.heading0) > 0.0);
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked}");
}
