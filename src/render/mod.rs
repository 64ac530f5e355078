//! Pictures of a game's final state in the style of the paper's Figure 2:
//! SVG written directly, PNG rasterised from it with resvg and the embedded
//! font (`font.rs`), so both show the same text. The charts of `report` and
//! `compare` go through the same rasteriser.
//!
//! Area outlined, obstacles black, comm-poor zones shaded red, UGVs red
//! squares, UAVs purple squares, pursuers green, sensing circles, targets blue
//! with their trajectories, C-targets shaded blue; optionally a heat map of
//! the best gain or the best P_R under it all.

//!
//! `svg.rs` is the picture's frame and the order of its layers, `layers.rs`
//! the world and game layers, `heat.rs` the field heat map; this file the
//! file output and the rasterising.

pub mod font;
mod heat;
mod layers;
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

/// Rasterises SVG text to PNG bytes, `width` pixels wide, its text set in
/// the embedded font whatever family it names.
pub fn png(svg: &str, width: u32) -> Result<Vec<u8>, RenderError> {
    let options = resvg::usvg::Options {
        font_family: font::FAMILY.to_string(),
        fontdb: font::database(),
        ..resvg::usvg::Options::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &options)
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
