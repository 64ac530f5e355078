//! `report`'s figure: two histograms side by side, the capture rate per run
//! and the time to capture over all captures. The figure's title names the
//! scenario and the number of runs; each panel says what it counts, its n,
//! mean and bin width, and has axis descriptions with units and tick values.

use crate::cli::plot::{self, Area, CAPTION, FONT, LABEL, TICK, TITLE};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The figure's size in pixels.
const SIZE: (u32, u32) = (1200, 540);

/// Counts of values in `bins` bins of `width` from `lo`; the last bin is
/// closed on the right, so a capture rate of 1 falls in the bin [0.9, 1].
struct Histogram {
    lo: f64,
    width: f64,
    counts: Vec<u32>,
}

impl Histogram {
    /// Values binned; values below `lo` or past the last bin are not
    /// expected (rates lie in [0, 1], times in [0, max]) and go to the
    /// nearest bin.
    fn new(values: &[f64], lo: f64, width: f64, bins: usize) -> Histogram {
        let mut counts = vec![0u32; bins.max(1)];
        let last = counts.len() - 1;
        for &v in values {
            let b = ((v - lo) / width).floor().max(0.0) as usize;
            counts[b.min(last)] += 1;
        }
        Histogram { lo, width, counts }
    }

    fn hi(&self) -> f64 {
        self.lo + self.width * self.counts.len() as f64
    }
}

/// What one panel shows.
struct Panel<'a> {
    /// What is counted (the caption's start).
    what: &'a str,
    /// The x axis: the quantity and its unit.
    x_desc: &'a str,
    /// The y axis: what a bar counts.
    y_desc: &'a str,
    /// The bin width's unit, after its number ("" for shares).
    unit: &'a str,
    /// What the panel says when there is nothing to count.
    empty: &'a str,
    colour: RGBColor,
}

/// The figure as SVG text: `scenario` names the runs' scenario, `runs` how
/// many there are; `rates` holds a capture rate per run that had entries,
/// `times` every capture's time from entry (s).
pub(super) fn figure(
    scenario: &str,
    runs: usize,
    rates: &[f64],
    times: &[f64],
) -> anyhow::Result<String> {
    let rate_bins = Histogram::new(rates, 0.0, 0.1, 10);
    let t_max = times.iter().copied().fold(0.0, f64::max);
    let t_width = plot::nice_step(t_max, 15);
    let t_bins = Histogram::new(times, 0.0, t_width, (t_max / t_width).floor() as usize + 1);
    plot::svg_chart(SIZE, |root| {
        let title = format!("{scenario}: {runs} run{}", if runs == 1 { "" } else { "s" });
        let body = root.titled(&title, (FONT, TITLE))?;
        let (left, right) = body.split_horizontally(SIZE.0 / 2);
        let rate = Panel {
            what: "capture rate per run",
            x_desc: "capture rate (targets captured / entered)",
            y_desc: "runs",
            unit: "",
            empty: "no run had targets enter",
            colour: RGBColor(46, 139, 87),
        };
        panel(&left, &rate, &rate_bins, rates)?;
        let time = Panel {
            what: "time to capture, all captures",
            x_desc: "time from entry to capture (s)",
            y_desc: "captures",
            unit: " s",
            empty: "no captures",
            colour: RGBColor(70, 130, 180),
        };
        panel(&right, &time, &t_bins, times)
    })
}

/// One histogram with its caption, axes and bars.
fn panel(area: &Area<'_>, p: &Panel<'_>, h: &Histogram, values: &[f64]) -> anyhow::Result<()> {
    let decimals = plot::decimals_of(h.width);
    let caption = if values.is_empty() {
        p.what.to_string()
    } else {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        format!(
            "{} (n = {}, mean {}{}), bin width {}{}",
            p.what,
            values.len(),
            plot::tick(mean, decimals + 2),
            p.unit,
            plot::tick(h.width, decimals),
            p.unit
        )
    };
    let top = h.counts.iter().copied().max().unwrap_or(0).max(1);
    let y_step = plot::nice_step(top as f64, 6).max(1.0) as u32;
    let y_max = top.div_ceil(y_step) * y_step + y_step / 2 + 1;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION))
        .margin(14)
        .x_label_area_size(58)
        .y_label_area_size(64)
        .build_cartesian_2d(h.lo..h.hi(), 0u32..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(TRANSPARENT)
        .x_labels(h.counts.len() + 1)
        .y_labels((y_max / y_step + 1) as usize)
        .x_label_formatter(&|v| plot::tick(*v, decimals))
        .x_desc(p.x_desc)
        .y_desc(p.y_desc)
        .label_style((FONT, TICK))
        .axis_desc_style((FONT, LABEL))
        .draw()?;
    if values.is_empty() {
        let mid = ((h.lo + h.hi()) / 2.0, y_max / 2);
        let style =
            TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        chart.draw_series(std::iter::once(Text::new(p.empty.to_string(), mid, style)))?;
        return Ok(());
    }
    let bars = h.counts.iter().enumerate().map(|(i, &c)| {
        let a = h.lo + h.width * i as f64;
        let mut bar = Rectangle::new([(a, 0), (a + h.width, c)], p.colour.filled());
        bar.set_margin(0, 0, 1, 1);
        bar
    });
    chart.draw_series(bars)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rate_of_one_falls_in_the_last_bin() {
        let h = Histogram::new(&[0.0, 0.05, 0.1, 0.95, 1.0], 0.0, 0.1, 10);
        assert_eq!(h.counts, vec![2, 1, 0, 0, 0, 0, 0, 0, 0, 2]);
        assert!((h.hi() - 1.0).abs() < 1e-12);
    }
}
