//! What the charts of `report` and `compare` share: plotters drawing into an
//! SVG string (text stays text) laid out with the embedded font, the text
//! sizes, tick steps of 1, 2 or 5 × 10ⁿ, and writing a chart as .svg or as a
//! .png rasterised with that same font (`marcopolo::render::png`).

use anyhow::{anyhow, Context};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The family the charts name; registered with plotters as the embedded
/// font, and mapped to it by the rasteriser.
pub(crate) const FONT: &str = "sans-serif";

/// Text sizes in pixels: the chart's title, a panel's caption, axis
/// descriptions and tick labels.
pub(crate) const TITLE: u32 = 24;
/// See [`TITLE`].
pub(crate) const CAPTION: u32 = 19;
/// See [`TITLE`].
pub(crate) const LABEL: u32 = 16;
/// See [`TITLE`].
pub(crate) const TICK: u32 = 14;

/// A drawing area on an SVG string.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Registers the embedded font with plotters, once: plotters measures text
/// with it to lay labels out, so the layout fits the glyphs drawn.
fn register_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            marcopolo::render::font::DEJAVU_SANS,
        )
        .is_ok()
    });
    ok.then_some(())
        .ok_or_else(|| anyhow!("the embedded font could not be read"))
}

/// A chart `size` pixels large drawn by `draw` on white, as SVG text.
pub(crate) fn svg_chart(
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> anyhow::Result<()>,
) -> anyhow::Result<String> {
    register_font()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
    }
    Ok(out)
}

/// Writes a chart as SVG or, for a `.png` path, as a PNG `width` pixels wide.
pub(crate) fn write(path: &Path, svg: &str, width: u32) -> anyhow::Result<()> {
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let bytes = if png {
        marcopolo::render::png(svg, width)?
    } else {
        svg.as_bytes().to_vec()
    };
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// The smallest step of 1, 2 or 5 × 10ⁿ that cuts `span` into at most
/// `parts` pieces (1 for an empty span).
pub(crate) fn nice_step(span: f64, parts: usize) -> f64 {
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        return 1.0;
    }
    let raw = span / parts.max(1) as f64;
    let ten = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * ten)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * ten)
}

/// A number as a tick label: no trailing zeros, at most `decimals`.
pub(crate) fn tick(v: f64, decimals: usize) -> String {
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Decimals that show a step of `step` exactly (0 for 1, 2, 5, 10, …).
pub(crate) fn decimals_of(step: f64) -> usize {
    if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().max(0.0) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(1.0, 10), 0.1);
        assert_eq!(nice_step(430.0, 10), 50.0);
        assert_eq!(nice_step(12.0, 6), 2.0);
        assert_eq!(nice_step(0.0, 10), 1.0);
        assert_eq!(tick(0.30000000000000004, decimals_of(0.1)), "0.3");
        assert_eq!(tick(50.0, decimals_of(50.0)), "50");
    }
}
