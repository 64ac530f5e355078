//! Pictures that stand on their own: the charts of `report` and `compare`
//! carry their title, axis descriptions and tick values as SVG text, and
//! their PNGs show that text; the map has its legend, scale bar, seed and
//! time, and its cones and trails keep to the area S.

use cli_common::{marcopolo_ok, scenario_path};
use resvg::tiny_skia::Pixmap;

mod cli_common;

/// figure2 cut to 300 s, for speed.
fn short_scenario(dir: &std::path::Path) -> String {
    let text = std::fs::read_to_string(scenario_path("figure2.toml"))
        .unwrap()
        .replace("duration = 1200.0", "duration = 300.0");
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

/// The contents of every `<text>` element, entities decoded.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            let body = body.trim();
            Some(
                body.replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&amp;", "&"),
            )
        })
        .collect()
}

/// Fails naming what is missing from the texts.
fn has_texts(svg: &str, wanted: &[&str]) {
    let all = texts(svg);
    for w in wanted {
        assert!(
            all.iter().any(|t| t.contains(w)),
            "no text {w:?} among {all:?}"
        );
    }
}

/// The SVG with every `<text>` element removed.
fn without_text(svg: &str) -> String {
    let mut out = String::new();
    let mut rest = svg;
    while let Some(at) = rest.find("<text") {
        out.push_str(&rest[..at]);
        let end = rest[at..].find("</text>").expect("closed text") + at + "</text>".len();
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// Pixels that differ between two PNGs of one size inside the box
/// (x0, y0)–(x1, y1).
fn differing(a: &[u8], b: &[u8], (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
    let (a, b) = (
        Pixmap::decode_png(a).unwrap(),
        Pixmap::decode_png(b).unwrap(),
    );
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let mut n = 0;
    for y in y0..y1.min(a.height()) {
        for x in x0..x1.min(a.width()) {
            n += (a.pixel(x, y) != b.pixel(x, y)) as usize;
        }
    }
    n
}

#[test]
fn report_charts_name_what_they_show_and_their_png_shows_the_words() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let runs = path("runs.jsonl");
    marcopolo_ok(&["batch", &scenario, "--seeds", "0..6", "--out", &runs]);
    let (svg, png) = (path("report.svg"), path("report.png"));
    marcopolo_ok(&[
        "report",
        &runs,
        "--scenario",
        &scenario,
        "--svg",
        &svg,
        "--png",
        &png,
    ]);
    let svg = std::fs::read_to_string(&svg).unwrap();
    has_texts(
        &svg,
        &[
            "short.toml: 6 runs",
            "capture rate per run (n = 6",
            "bin width 0.1",
            "capture rate (targets captured / entered)",
            "runs",
            "time to capture, all captures",
            "time from entry to capture (s)",
            "captures",
            "0.5",
            "0.9",
        ],
    );
    // Tick values of both axes: the rate's tenths and some count.
    let all = texts(&svg);
    assert!(all.iter().any(|t| t == "0.3"), "{all:?}");
    assert!(all.iter().any(|t| t == "2"), "{all:?}");
    // The PNG is the SVG rasterised; without its text elements the title
    // band and the y axis's labels go blank.
    let written = std::fs::read(&png).unwrap();
    assert_eq!(written, marcopolo::render::png(&svg, 1200).unwrap());
    let bare = marcopolo::render::png(&without_text(&svg), 1200).unwrap();
    let title = differing(&written, &bare, (300, 0, 900, 36));
    let y_labels = differing(&written, &bare, (0, 60, 70, 480));
    assert!(title > 500 && y_labels > 200, "{title} {y_labels}");
}

#[test]
fn without_the_scenario_the_report_title_names_the_files_and_hash() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let runs = dir.path().join("runs.jsonl");
    let runs = runs.to_str().unwrap();
    marcopolo_ok(&["batch", &scenario, "--seeds", "0..2", "--out", runs]);
    let svg = dir.path().join("r.svg");
    marcopolo_ok(&["report", runs, "--svg", svg.to_str().unwrap()]);
    has_texts(
        &std::fs::read_to_string(&svg).unwrap(),
        &["runs.jsonl (scenario fnv1a64:", "2 runs"],
    );
    let out = cli_common::marcopolo(&[
        "report",
        runs,
        "--scenario",
        &scenario_path("figure2.toml"),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--scenario"), "{err}");
}

#[test]
fn the_compare_chart_draws_every_metric_with_its_axis_and_units() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let svg = dir.path().join("chart.svg");
    marcopolo_ok(&[
        "compare",
        &scenario,
        "--vary",
        "game.strategy=reward,static",
        "--runs",
        "3",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let svg = std::fs::read_to_string(&svg).unwrap();
    has_texts(
        &svg,
        &[
            "short.toml: 2 variants × seeds 1–3 (3 each, the same for all)",
            "95% interval",
            "capture rate",
            "time to capture (s)",
            "distance per sensor (m)",
            "share of targets entered",
            "time (s)",
            "distance (m)",
            "variant 0: game.strategy=reward (baseline)",
            "variant 1: game.strategy=static",
            "0.4",
        ],
    );
}

/// The numbers of an SVG path's `d` or a polygon's `points`, as (x, y).
fn coordinates(data: &str) -> Vec<(f64, f64)> {
    let numbers: Vec<f64> = data
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    numbers.chunks(2).map(|p| (p[0], p[1])).collect()
}

/// The value of attribute `name` on every element of class `class`.
fn attributes(svg: &str, class: &str, name: &str) -> Vec<String> {
    let key = format!("{name}=\"");
    svg.lines()
        .filter(|l| l.contains(&format!("class=\"{class}\"")))
        .map(|l| {
            let at = l.find(&key).unwrap() + key.len();
            l[at..at + l[at..].find('"').unwrap()].to_string()
        })
        .collect()
}

/// Whether p is inside the polygon or within `tol` of its boundary.
fn in_polygon(p: (f64, f64), poly: &[(f64, f64)], tol: f64) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
        if (a.0 + t * dx - p.0).hypot(a.1 + t * dy - p.1) <= tol {
            return true;
        }
        if (a.1 > p.1) != (b.1 > p.1) && p.0 < a.0 + (p.1 - a.1) / (b.1 - a.1) * dx {
            inside = !inside;
        }
    }
    inside
}

#[test]
fn the_map_has_a_legend_a_scale_and_keeps_cones_and_trails_in_the_area() {
    let dir = tempfile::tempdir().unwrap();
    let mut cones = 0;
    // Seeds 1 and 4 end with a partially observed track, so a cone.
    for seed in ["1", "4"] {
        let svg = dir.path().join(format!("map{seed}.svg"));
        marcopolo_ok(&[
            "sim",
            &scenario_path("figure2.toml"),
            "--seed",
            seed,
            "--render",
            svg.to_str().unwrap(),
            "--render-field",
            "gain",
        ]);
        let svg = std::fs::read_to_string(&svg).unwrap();
        has_texts(
            &svg,
            &[
                "figure2.toml",
                &format!("seed {seed}, game time t = 1200.0 s"),
                "UGV",
                "UAV",
                "target",
                "detection",
                "capture",
                "C-target",
                "obstacle",
                "comm-poor zone",
                "heat map: best gain per cell",
                "brown: loss, teal: gain, white: 0",
                " m",
                "x (m)",
                "y (m)",
            ],
        );
        // The legend lists what the picture draws, and only that.
        let all = texts(&svg);
        for (class, entry) in [("escaped", "escaped target"), ("cone", "C-target")] {
            assert_eq!(
                svg.contains(&format!("class=\"{class}\"")),
                all.iter().any(|t| t.contains(entry)),
                "{entry:?} in the legend but not drawn, or drawn but not in it"
            );
        }
        // Each sensor is labelled with its id.
        assert!(svg.matches("class=\"sensor-id\"").count() >= 2);
        let after = svg.split("id=\"area\" points=\"").nth(1).unwrap();
        let area = coordinates(&after[..after.find('"').unwrap()]);
        let area = &area;
        let mut checked = 0;
        for class in ["cone", "cone-edge", "trail"] {
            for d in attributes(&svg, class, "d") {
                for p in coordinates(&d) {
                    assert!(in_polygon(p, area, 0.05), "{class} point {p:?} outside S");
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked} points");
        cones += attributes(&svg, "cone", "d").len();
    }
    assert!(cones > 0, "no run drew a cone");
}
