//! Pictures of a game's final state in the style of the paper's Figure 2:
//! SVG written directly, PNG rasterised from it with resvg.
//!
//! Area outlined, obstacles black, comm-poor zones shaded red, UGVs red
//! squares, UAVs purple squares, pursuers green, sensing circles, targets blue
//! with their trajectories, C-targets shaded blue; optionally a heat map of
//! the best gain or the best P_R under it all.

use crate::game::sensor::{SensorMode, Task};
use crate::game::target::TargetMode;
use crate::game::FinalState;
use crate::world::Scenario;
use glam::Vec2;
use std::fmt::Write as _;
use std::path::Path;

/// Sensor colours by kind index: UGV red, UAV purple (Figure 2), then others.
const KIND_COLOURS: [&str; 4] = ["red", "purple", "darkorange", "teal"];

/// Heat maps `--render-field` can draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FieldOverlay {
    /// The best gain over sensors, per cell.
    Gain,
    /// The best P_R over tracks and sensors, per cell.
    PR,
}

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// An extension other than .svg or .png.
    #[error("{0}: the picture's extension must be .svg or .png")]
    Extension(String),
    /// Rasterising failed.
    #[error("rasterising: {0}")]
    Raster(String),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Checks a picture path's extension before any work is done.
pub fn check_extension(path: &Path) -> Result<(), RenderError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") | Some("png") => Ok(()),
        _ => Err(RenderError::Extension(path.display().to_string())),
    }
}

/// Writes the final state as SVG or PNG, by extension.
pub fn render_file(
    path: &Path,
    scenario: &Scenario,
    state: &FinalState,
    overlay: Option<FieldOverlay>,
) -> Result<(), RenderError> {
    check_extension(path)?;
    let svg = svg(scenario, state, overlay);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        std::fs::write(path, png(&svg, 1000)?)?;
    } else {
        std::fs::write(path, svg)?;
    }
    Ok(())
}

/// Rasterises SVG text to PNG bytes, `width` pixels wide.
pub fn png(svg: &str, width: u32) -> Result<Vec<u8>, RenderError> {
    let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default())
        .map_err(|e| RenderError::Raster(e.to_string()))?;
    let size = tree.size();
    let scale = width as f32 / size.width();
    let height = (size.height() * scale).ceil() as u32;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height.max(1))
        .ok_or_else(|| RenderError::Raster("empty picture".into()))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| RenderError::Raster(e.to_string()))
}

/// The picture as SVG text. World y points up; SVG y points down.
pub fn svg(scenario: &Scenario, state: &FinalState, overlay: Option<FieldOverlay>) -> String {
    let world = &scenario.world;
    let (min, max) = world.area.bounds();
    let margin = 0.03 * (max - min).max_element();
    let (w, h) = (max.x - min.x + 2.0 * margin, max.y - min.y + 2.0 * margin);
    let map = |p: Vec2| (p.x - min.x + margin, max.y - p.y + margin);
    let points = |ps: &[Vec2]| {
        ps.iter()
            .map(|&p| {
                let (x, y) = map(p);
                format!("{x:.2},{y:.2}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let stroke = 0.002 * w.max(h);
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:.2} {h:.2}" width="{:.0}" height="{:.0}">"#,
        w * 5.0,
        h * 5.0
    );
    let _ = writeln!(
        out,
        r#"<rect x="0" y="0" width="{w:.2}" height="{h:.2}" fill="white"/>"#
    );
    if let (Some(kind), Some(fields)) = (overlay, &state.fields) {
        let cells = fields.cells();
        let values: Vec<f32> = (0..cells)
            .map(|c| {
                let best = |it: &mut dyn Iterator<Item = f32>| {
                    it.filter(|v| !v.is_nan()).fold(f32::NAN, f32::max)
                };
                match kind {
                    FieldOverlay::Gain => {
                        best(&mut (0..fields.n_sensors).map(|j| fields.gain_of(j)[c]))
                    }
                    FieldOverlay::PR => best(
                        &mut (0..fields.n_tracks)
                            .flat_map(|t| (0..fields.n_sensors).map(move |j| (t, j)))
                            .map(|(t, j)| fields.p_r_of(t, j)[c]),
                    ),
                }
            })
            .collect();
        let (lo, hi) = values
            .iter()
            .filter(|v| !v.is_nan())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let shape = &scenario.grid;
        let cell = shape.cell;
        let origin = world.area.bounds().0;
        for (c, v) in values.iter().enumerate() {
            if v.is_nan() || hi <= lo {
                continue;
            }
            let s = (v - lo) / (hi - lo);
            let nx = ((max.x - min.x) / cell).ceil().max(1.0) as usize;
            let (ix, iy) = (c % nx, c / nx);
            let corner = origin + Vec2::new(ix as f32 * cell, (iy + 1) as f32 * cell);
            let (x, y) = map(corner);
            let _ = writeln!(
                out,
                r#"<rect x="{x:.2}" y="{y:.2}" width="{cell:.2}" height="{cell:.2}" fill="rgb(255,{g},{b})" fill-opacity="0.6"/>"#,
                g = (255.0 * (1.0 - 0.8 * s)) as u8,
                b = (255.0 * (1.0 - s)) as u8
            );
        }
    }
    let _ = writeln!(
        out,
        r#"<polygon points="{}" fill="none" stroke="black" stroke-width="{:.3}"/>"#,
        points(world.area.vertices()),
        2.0 * stroke
    );
    for z in &world.zones {
        let _ = writeln!(
            out,
            r#"<polygon points="{}" fill="red" fill-opacity="0.25" stroke="red" stroke-width="{stroke:.3}"/>"#,
            points(z.vertices())
        );
    }
    for o in &world.obstacles {
        let _ = writeln!(
            out,
            r#"<polygon points="{}" fill="black"/>"#,
            points(o.vertices())
        );
    }
    // C-targets: the cone clipped to the picture, for the largest sensing radius.
    let r_max = world.sensors.iter().map(|s| s.radius).fold(0.0, f32::max);
    let reach = (max - min).length();
    for cone in &state.cones {
        let a = scenario
            .coverage
            .cone
            .apex_half_width
            .unwrap_or(scenario.coverage.epsilon * r_max);
        let tan = scenario.coverage.cone.half_angle.tan();
        let x = cone.x_axis();
        let far = cone.origin + cone.axis * reach;
        let quad = [
            cone.origin - x * a,
            cone.origin + x * a,
            far + x * (a + reach * tan),
            far - x * (a + reach * tan),
        ];
        let _ = writeln!(
            out,
            r#"<polygon points="{}" fill="blue" fill-opacity="0.15" stroke="blue" stroke-opacity="0.4" stroke-width="{stroke:.3}"/>"#,
            points(&quad)
        );
    }
    for t in &state.targets {
        if t.trail.len() > 1 {
            let _ = writeln!(
                out,
                r#"<polyline points="{}" fill="none" stroke="blue" stroke-width="{stroke:.3}" stroke-opacity="0.7"/>"#,
                points(&t.trail)
            );
        }
        let p = t.state.position;
        let size = 0.012 * w.max(h);
        let diamond = [
            p + Vec2::new(0.0, size),
            p + Vec2::new(size, 0.0),
            p - Vec2::new(0.0, size),
            p - Vec2::new(size, 0.0),
        ];
        let fill = match t.mode {
            TargetMode::Captured => "none",
            _ => "blue",
        };
        let _ = writeln!(
            out,
            r#"<polygon points="{}" fill="{fill}" stroke="blue" stroke-width="{stroke:.3}"/>"#,
            points(&diamond)
        );
    }
    for s in &state.sensors {
        let (cx, cy) = map(s.position);
        let pursuing = s.mode == SensorMode::Pursuing || matches!(s.task, Task::Pursue { .. });
        let colour = if pursuing {
            "green"
        } else {
            KIND_COLOURS[s.kind.index() % KIND_COLOURS.len()]
        };
        let _ = writeln!(
            out,
            r#"<circle cx="{cx:.2}" cy="{cy:.2}" r="{:.2}" fill="none" stroke="{colour}" stroke-width="{stroke:.3}"/>"#,
            s.radius
        );
        let half = 0.012 * w.max(h);
        let _ = writeln!(
            out,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{colour}"/>"#,
            cx - half,
            cy - half,
            2.0 * half,
            2.0 * half
        );
    }
    out.push_str("</svg>\n");
    out
}
