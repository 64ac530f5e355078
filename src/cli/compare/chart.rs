//! The chart of a `compare`: one panel per compared metric (capture rate
//! first), one bar per variant with its 95% interval as an error bar, each
//! panel with its own axis and unit; the title names the scenario, the
//! variants and the seeds, and a legend under the panels names the variants.
//! With the front (`--front`, and always in a PNG) a row above the panels
//! draws it (`front.rs`).
//! SVG text (`--svg`), rasterised for `--png`.

use super::front;
use super::table::{seed_span, Table};
use super::variants::Variant;
use crate::cli::plot::{self, Area, CAPTION, FONT, LABEL, TICK, TITLE};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Colours of the variants, in order (repeating after ten).
const COLOURS: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Panels per row, the chart's width, a panel row's height, and one legend
/// line's height (pixels).
const COLUMNS: usize = 3;
/// See [`COLUMNS`].
const WIDTH: u32 = 1500;
/// See [`COLUMNS`].
const ROW: u32 = 330;
/// See [`COLUMNS`].
const LEGEND_LINE: u32 = 24;
/// The height of the front's row (pixels), above the panels.
const FRONT_ROW: u32 = 480;

/// The y axis's description of a metric, by its key: what the number is a
/// share of, or its unit.
fn y_desc(key: &str, share: bool) -> &'static str {
    match key {
        "investigation_success" => "share of investigations",
        "false_pursuit_share" => "share of pursuits",
        "time_to_capture" => "time (s)",
        "distance_per_sensor" => "distance (m)",
        "investigations" => "per run",
        _ if share => "share of targets entered",
        _ => "per run",
    }
}

/// The chart's title: the scenario, the variants, the seeds (`a..b`, end
/// excluded, written inclusive: "seeds 1–3") and every setting all variants
/// share (`--vary` flags of one value).
pub(super) fn title(
    scenario: &str,
    (a, b): (u64, u64),
    fixed: &[(String, toml_edit::Value)],
    variants: usize,
) -> String {
    let mut title = format!(
        "{scenario}: {variants} variants × {} ({} each, the same for all), \
         mean with 95% interval",
        seed_span((a, b)),
        b - a
    );
    if !fixed.is_empty() {
        let set: Vec<String> = (fixed.iter())
            .map(|(k, v)| format!("{k} = {}", v.to_string().trim()))
            .collect();
        title.push_str(&format!("; all with {}", set.join(", ")));
    }
    title
}

/// The chart as SVG text: `scenario` names the scenario, `seeds` the seed
/// range every variant ran, `fixed` the settings they share.
pub(super) fn chart(
    scenario: &str,
    seeds: (u64, u64),
    fixed: &[(String, toml_edit::Value)],
    variants: &[Variant],
    t: &Table,
    with_front: bool,
) -> anyhow::Result<String> {
    let rows = t.metrics.len().div_ceil(COLUMNS).max(1) as u32;
    let front_row = if with_front { FRONT_ROW } else { 0 };
    let legend = 16 + LEGEND_LINE * variants.len() as u32;
    let height = 40 + front_row + ROW * rows + legend;
    plot::svg_chart((WIDTH, height), |root| {
        let title = title(scenario, seeds, fixed, variants.len());
        let mut body = root.titled(&title, (FONT, TITLE))?;
        if with_front {
            let (top, rest) = body.split_vertically(front_row);
            let halves = top.split_evenly((1, 2));
            let colour = |i: usize| COLOURS[i % COLOURS.len()];
            for (k, area) in halves.iter().enumerate() {
                front::panel(area, t, k, &colour)?;
            }
            body = rest;
        }
        let (grid, key) = body.split_vertically(ROW * rows);
        let panels = grid.split_evenly((rows as usize, COLUMNS));
        for (j, area) in panels.iter().enumerate().take(t.metrics.len()) {
            panel(area, t, j, variants.len())?;
        }
        key_of(&key, variants)
    })
}

/// Metric `j`'s panel: a bar per variant with a value, its error bar where
/// it has an interval, the variants' numbers under the bars.
fn panel(area: &Area<'_>, t: &Table, j: usize, n: usize) -> anyhow::Result<()> {
    let metric = t.metrics[j];
    let rows: Vec<_> = t.estimates.iter().map(|row| row[j]).collect();
    let top = rows
        .iter()
        .flatten()
        .map(|e| e.hi.unwrap_or(e.mean).max(e.mean))
        .fold(0.0, f64::max);
    let y_max = if metric.share {
        1.0
    } else {
        let step = plot::nice_step(top, 5);
        ((top / step).floor() + 1.0) * step
    };
    let decimals = plot::decimals_of(plot::nice_step(y_max, 5));
    let mut chart = ChartBuilder::on(area)
        .caption(metric.name, (FONT, CAPTION))
        .margin(10)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .x_labels(n + 2)
        .y_labels(6)
        .x_label_formatter(&|v| variant_number(*v, n))
        .y_label_formatter(&|v| plot::tick(*v, decimals))
        .y_desc(y_desc(metric.key, metric.share))
        .label_style((FONT, TICK))
        .axis_desc_style((FONT, LABEL))
        .draw()?;
    for (i, e) in rows.iter().enumerate() {
        let x = i as f64;
        let Some(e) = e else {
            // No run gave a value: said, not left as a gap.
            let style =
                TextStyle::from((FONT, TICK).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
            chart.draw_series(std::iter::once(Text::new("n/a", (x, 0.02 * y_max), style)))?;
            continue;
        };
        let colour = COLOURS[i % COLOURS.len()];
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x - 0.35, 0.0), (x + 0.35, e.mean.clamp(0.0, y_max))],
            colour.filled(),
        )))?;
        if let (Some(lo), Some(hi)) = (e.lo, e.hi) {
            // The interval as computed; only its drawing stops at the axis.
            let (lo, hi) = (lo.clamp(0.0, y_max), hi.clamp(0.0, y_max));
            let cap = 0.12;
            let style = BLACK.stroke_width(2);
            chart.draw_series([
                PathElement::new(vec![(x, lo), (x, hi)], style),
                PathElement::new(vec![(x - cap, lo), (x + cap, lo)], style),
                PathElement::new(vec![(x - cap, hi), (x + cap, hi)], style),
            ])?;
        }
    }
    Ok(())
}

/// The tick label at `v` on a panel's x axis: the variant's number where
/// `v` is one, nothing between.
fn variant_number(v: f64, n: usize) -> String {
    let i = v.round();
    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < n {
        format!("{}", i as usize)
    } else {
        String::new()
    }
}

/// The legend: each variant's colour, number and label.
fn key_of(area: &Area<'_>, variants: &[Variant]) -> anyhow::Result<()> {
    let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, v) in variants.iter().enumerate() {
        let y = 8 + (LEGEND_LINE * i as u32 + LEGEND_LINE / 2) as i32;
        let colour = COLOURS[i % COLOURS.len()];
        area.draw(&Rectangle::new([(80, y - 8), (96, y + 8)], colour.filled()))?;
        let base = if i == 0 { " (baseline)" } else { "" };
        let text = format!("variant {i}: {}{base}", v.label);
        area.draw(&Text::new(text, (106, y), style.clone()))?;
    }
    Ok(())
}
