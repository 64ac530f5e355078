//! Pictures of a game's final state in the style of the paper's Figure 2,
//! each readable on its own: a title line with the seed and the game time,
//! a legend, a scale bar in metres, and under a heat map its colour scale.
//! SVG written directly; PNG rasterised from that same SVG with resvg and the
//! embedded font (`font.rs`), so both show the same text. The charts of
//! `report` and `compare` go through the same rasteriser.
//!
//! Area outlined, obstacles black, comm-poor zones shaded red, UGVs red
//! squares, UAVs purple squares, pursuers green, sensing circles, targets blue
//! with their trajectories, detections as crosses, captures ringed green,
//! C-targets shaded blue (cones and trails clipped to S); optionally a heat
//! map of the best gain or the best P_R under it all.
//!
//! `canvas.rs` is the picture's frame and layout, `svg.rs` the layer order, `layers.rs` the
//! world and game layers, `clip.rs` the clipping to S, `heat.rs` the field
//! heat map, `legend.rs` the title, scale bar and legend; this file the file
//! output and the rasterising.

mod canvas;
mod clip;
pub mod font;
mod frame;
mod heat;
mod layers;
mod legend;
mod svg;

pub use svg::svg;

use crate::game::FinalState;
use crate::world::Scenario;
use std::path::Path;

/// Heat maps `--render-field` can draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FieldOverlay {
    /// The best gain over sensors, per cell.
    Gain,
    /// The best P_R over tracks and sensors, per cell.
    #[value(name = "p_r", alias = "pr")]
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

/// Writes the final state as SVG or PNG (at the SVG's size), by extension;
/// `title` names what is drawn (the scenario).
pub fn render_file(
    path: &Path,
    scenario: &Scenario,
    state: &FinalState,
    overlay: Option<FieldOverlay>,
    title: &str,
) -> Result<(), RenderError> {
    check_extension(path)?;
    let svg = svg(scenario, state, overlay, title);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        std::fs::write(path, png(&svg, 0)?)?;
    } else {
        std::fs::write(path, svg)?;
    }
    Ok(())
}

/// Rasterises SVG text to PNG bytes, `width` pixels wide (0: the SVG's own
/// width), its text set in the embedded font whatever family it names.
pub fn png(svg: &str, width: u32) -> Result<Vec<u8>, RenderError> {
    raster(svg, width)?
        .encode_png()
        .map_err(|e| RenderError::Raster(e.to_string()))
}

/// A picture as pixels: 8-bit RGB, row-major from the top row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rgb {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `height × width × 3` bytes.
    pub pixels: Vec<u8>,
}

/// Rasterises SVG text to RGB pixels, as [`png`] does.
pub fn rgb(svg: &str, width: u32) -> Result<Rgb, RenderError> {
    let pixmap = raster(svg, width)?;
    // The background is opaque white, so every pixel is opaque and its
    // premultiplied colour is its colour.
    let pixels = pixmap
        .pixels()
        .iter()
        .flat_map(|p| [p.red(), p.green(), p.blue()])
        .collect();
    Ok(Rgb {
        width: pixmap.width(),
        height: pixmap.height(),
        pixels,
    })
}

fn raster(svg: &str, width: u32) -> Result<resvg::tiny_skia::Pixmap, RenderError> {
    let options = resvg::usvg::Options {
        font_family: font::FAMILY.to_string(),
        fontdb: font::database(),
        ..resvg::usvg::Options::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &options)
        .map_err(|e| RenderError::Raster(e.to_string()))?;
    let size = tree.size();
    let scale = if width == 0 {
        1.0
    } else {
        width as f32 / size.width()
    };
    // Exactly the width asked for: a scale's rounding must not add a column.
    let width = if width == 0 {
        size.width().ceil() as u32
    } else {
        width
    };
    let height = (size.height() * scale).ceil() as u32;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(width, height.max(1))
        .ok_or_else(|| RenderError::Raster("empty picture".into()))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
}

/// A value as the legends print it: three significant digits, no exponent
/// for the ranges fields have.
fn number(v: f32) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 8) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}
