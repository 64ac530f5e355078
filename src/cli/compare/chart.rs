//! The chart of a `compare`: the shares per variant as grouped bars with
//! their 95% intervals, as SVG text (`--svg`, and rendered for `--png`).

use super::table::Table;
use super::variants::Variant;
use std::fmt::Write as _;

/// Escapes text for SVG.
fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Colours of the variants, in order (repeating after ten).
const COLOURS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// Edges of the plot area in SVG units (the canvas is 1000 wide; `TOP` and
/// `BOTTOM` are the heights of shares 1 and 0).
const LEFT: f64 = 60.0;
/// See [`LEFT`].
const RIGHT: f64 = 980.0;
/// See [`LEFT`].
const TOP: f64 = 50.0;
/// See [`LEFT`].
const BOTTOM: f64 = 370.0;

/// The height on the canvas of a share, clamped to [0, 1].
fn y(v: f64) -> f64 {
    BOTTOM - (BOTTOM - TOP) * v.clamp(0.0, 1.0)
}

/// The shares as grouped bars (one group per metric, one bar per variant)
/// with 95% error bars and a legend, as SVG text.
pub(super) fn chart(variants: &[Variant], t: &Table) -> String {
    let shares: Vec<usize> = (0..t.metrics.len())
        .filter(|&j| t.metrics[j].share)
        .collect();
    // Room under the axis for the metric names and one legend row per variant.
    let height = BOTTOM + 50.0 + 18.0 * variants.len() as f64 + 10.0;
    let mut out = String::new();
    canvas(&mut out, height);
    axes(&mut out);
    let group = (RIGHT - LEFT) / shares.len().max(1) as f64;
    let bar = group * 0.8 / variants.len().max(1) as f64;
    for (g, &j) in shares.iter().enumerate() {
        let x0 = LEFT + g as f64 * group + group * 0.1;
        bar_group(&mut out, t, j, x0, group, bar);
    }
    legend(&mut out, variants);
    out.push_str("</svg>\n");
    out
}

/// The opening tag, a white background and the title.
fn canvas(out: &mut String, height: f64) {
    let _ = write!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 {height}" width="1000" height="{height}" font-family="sans-serif">"#
    );
    let _ = write!(
        out,
        r#"<rect width="1000" height="{height}" fill="white"/>"#
    );
    let _ = write!(
        out,
        r#"<text x="500" y="25" font-size="18" text-anchor="middle">Shares per variant, mean with 95% interval (same seeds)</text>"#
    );
}

/// Grid lines with their labels at every quarter, and the two axes.
fn axes(out: &mut String) {
    let (left, right, top, bottom) = (LEFT, RIGHT, TOP, BOTTOM);
    for tick in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let ty = y(tick);
        let _ = write!(
            out,
            r##"<line x1="{left}" y1="{ty:.1}" x2="{right}" y2="{ty:.1}" stroke="#dddddd" stroke-width="1"/><text x="{}" y="{:.1}" font-size="12" text-anchor="end">{tick}</text>"##,
            left - 6.0,
            ty + 4.0
        );
    }
    let _ = write!(
        out,
        r#"<line x1="{left}" y1="{bottom}" x2="{right}" y2="{bottom}" stroke="black" stroke-width="1.5"/><line x1="{left}" y1="{top}" x2="{left}" y2="{bottom}" stroke="black" stroke-width="1.5"/>"#
    );
}

/// Metric `j`'s group from `x0`: a bar per variant that has a value, with
/// its error bar where it has an interval, and the metric's name below.
fn bar_group(out: &mut String, t: &Table, j: usize, x0: f64, group: f64, bar: f64) {
    for (i, row) in t.estimates.iter().enumerate() {
        let Some(e) = &row[j] else { continue };
        let x = x0 + i as f64 * bar;
        let colour = COLOURS[i % COLOURS.len()];
        let _ = write!(
            out,
            r#"<rect x="{x:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{colour}"/>"#,
            y(e.mean),
            bar * 0.9,
            BOTTOM - y(e.mean)
        );
        if let (Some(lo), Some(hi)) = (e.lo, e.hi) {
            error_bar(out, x + bar * 0.45, (y(lo), y(hi)), (bar * 0.2).min(6.0));
        }
    }
    let _ = write!(
        out,
        r#"<text x="{:.1}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
        x0 + group * 0.4,
        BOTTOM + 20.0,
        xml(t.metrics[j].name)
    );
}

/// A vertical line at `cx` between the heights `ylo` and `yhi`, with caps
/// `cap` wide on either side.
fn error_bar(out: &mut String, cx: f64, (ylo, yhi): (f64, f64), cap: f64) {
    let _ = write!(
        out,
        r#"<path d="M{cx:.1} {ylo:.1}V{yhi:.1}M{:.1} {ylo:.1}H{:.1}M{:.1} {yhi:.1}H{:.1}" stroke="black" stroke-width="1.2" fill="none"/>"#,
        cx - cap,
        cx + cap,
        cx - cap,
        cx + cap
    );
}

/// One row per variant under the axis: its colour and its label.
fn legend(out: &mut String, variants: &[Variant]) {
    let left = LEFT;
    for (i, v) in variants.iter().enumerate() {
        let ly = BOTTOM + 45.0 + 18.0 * i as f64;
        let colour = COLOURS[i % COLOURS.len()];
        let base = if i == 0 { " (baseline)" } else { "" };
        let _ = write!(
            out,
            r#"<rect x="{left}" y="{:.1}" width="12" height="12" fill="{colour}"/><text x="{}" y="{:.1}" font-size="13">{}{base}</text>"#,
            ly - 10.0,
            left + 18.0,
            ly,
            xml(&v.label)
        );
    }
}
