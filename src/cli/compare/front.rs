//! The front of a `compare`: what each variant captures against what it
//! pays in distance per sensor. A variant is on the front when no other
//! captures at least as much for at most the same distance, and strictly
//! better in one (compared on the means). Drawn as two panels — capture
//! rate, and captures by the target's own pursuer, against distance per
//! sensor — each point with its 95% interval on both axes and the front
//! joined by a line.
//!
//! Not a significance test: the intervals are drawn so a reader sees which
//! differences on the front are within noise.

use super::table::Table;
use crate::cli::plot::{self, Area, CAPTION, FONT, LABEL, TICK};
use marcopolo::stats::Estimate;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The metrics a front is drawn in: y (one panel each), then x.
pub(super) const FRONT_Y: [&str; 2] = ["capture_rate", "captures_by_pursuer"];
/// See [`FRONT_Y`].
pub(super) const FRONT_X: &str = "distance_per_sensor";

/// Estimates of metric `key` per variant (`None` where no run gave one, or
/// the metric is not compared).
fn column(t: &Table, key: &str) -> Vec<Option<Estimate>> {
    let j = t.metrics.iter().position(|m| m.key == key);
    t.estimates
        .iter()
        .map(|row| j.and_then(|j| row[j]))
        .collect()
}

/// The variants on the capture-rate front, by increasing distance.
pub(super) fn front(t: &Table) -> Vec<usize> {
    let (y, x) = (column(t, FRONT_Y[0]), column(t, FRONT_X));
    let points: Vec<(usize, f64, f64)> = (0..t.estimates.len())
        .filter_map(|i| Some((i, x[i]?.mean, y[i]?.mean)))
        .collect();
    let dominated = |&(i, xi, yi): &(usize, f64, f64)| {
        points
            .iter()
            .any(|&(j, xj, yj)| j != i && xj <= xi && yj >= yi && (xj < xi || yj > yi))
    };
    let mut on: Vec<(usize, f64, f64)> = points.iter().copied().filter(|p| !dominated(p)).collect();
    on.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    on.into_iter().map(|p| p.0).collect()
}

/// Panel `k` of the front (y = [`FRONT_Y`]`[k]`), variants coloured by `colour`.
pub(super) fn panel(
    area: &Area<'_>,
    t: &Table,
    k: usize,
    colour: &dyn Fn(usize) -> RGBColor,
) -> anyhow::Result<()> {
    let (ys, xs) = (column(t, FRONT_Y[k]), column(t, FRONT_X));
    let name = t
        .metrics
        .iter()
        .find(|m| m.key == FRONT_Y[k])
        .map_or(FRONT_Y[k], |m| m.name);
    let far = |e: &Option<Estimate>| e.map_or(0.0, |e| e.hi.unwrap_or(e.mean).max(e.mean));
    let x_top = xs.iter().map(far).fold(0.0, f64::max);
    let x_step = plot::nice_step(x_top.max(1.0), 5);
    let x_max = ((x_top / x_step).floor() + 1.0) * x_step;
    let y_top = ys.iter().map(far).fold(0.0, f64::max);
    let y_step = plot::nice_step(y_top.max(0.01), 5);
    let y_max = (((y_top / y_step).floor() + 1.0) * y_step).min(1.0);
    let (xd, yd) = (
        plot::decimals_of(plot::nice_step(x_max, 5)),
        plot::decimals_of(plot::nice_step(y_max, 5)),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{name} against distance"), (FONT, CAPTION))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&|v| plot::tick(*v, xd))
        .y_label_formatter(&|v| plot::tick(*v, yd))
        .x_desc("distance per sensor (m)")
        .y_desc("share of targets entered")
        .label_style((FONT, TICK))
        .axis_desc_style((FONT, LABEL))
        .draw()?;
    if k == 0 {
        let line: Vec<(f64, f64)> = front(t)
            .into_iter()
            .filter_map(|i| Some((xs[i]?.mean, ys[i]?.mean)))
            .collect();
        chart.draw_series(std::iter::once(PathElement::new(
            line,
            BLACK.stroke_width(1),
        )))?;
    }
    let label = TextStyle::from((FONT, TICK).into_font()).pos(Pos::new(HPos::Left, VPos::Bottom));
    for i in 0..t.estimates.len() {
        let (Some(x), Some(y)) = (xs[i], ys[i]) else {
            continue;
        };
        let c = colour(i);
        let style = c.stroke_width(2);
        if let (Some(lo), Some(hi)) = (x.lo, x.hi) {
            let (lo, hi) = (lo.clamp(0.0, x_max), hi.clamp(0.0, x_max));
            chart.draw_series([PathElement::new(vec![(lo, y.mean), (hi, y.mean)], style)])?;
        }
        if let (Some(lo), Some(hi)) = (y.lo, y.hi) {
            let (lo, hi) = (lo.clamp(0.0, y_max), hi.clamp(0.0, y_max));
            chart.draw_series([PathElement::new(vec![(x.mean, lo), (x.mean, hi)], style)])?;
        }
        chart.draw_series([Circle::new((x.mean, y.mean), 5, c.filled())])?;
        let at = (x.mean + 0.01 * x_max, y.mean + 0.01 * y_max);
        chart.draw_series([Text::new(i.to_string(), at, label.clone())])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::batch::METRICS;

    fn estimate(mean: f64) -> Option<Estimate> {
        Some(Estimate {
            n: 10,
            mean,
            sd: Some(0.1),
            half_width: Some(0.05),
            lo: Some(mean - 0.05),
            hi: Some(mean + 0.05),
        })
    }

    /// A table of (distance, capture rate) per variant.
    fn table(points: &[(Option<f64>, Option<f64>)]) -> Table {
        let metrics: Vec<_> = METRICS
            .iter()
            .filter(|m| m.key == FRONT_X || m.key == FRONT_Y[0])
            .collect();
        let estimates = points
            .iter()
            .map(|&(x, y)| {
                metrics
                    .iter()
                    .map(|m| {
                        if m.key == FRONT_X {
                            x.and_then(estimate)
                        } else {
                            y.and_then(estimate)
                        }
                    })
                    .collect()
            })
            .collect();
        Table {
            metrics,
            estimates,
            differences: vec![vec![]; points.len()],
        }
    }

    #[test]
    fn the_front_leaves_out_dominated_and_missing_points_and_keeps_ties_apart() {
        let t = table(&[
            (Some(30.0), Some(0.33)),   // 0: on the front
            (Some(0.0), Some(0.15)),    // 1: cheapest
            (Some(4600.0), Some(0.37)), // 2: most captures
            (Some(1000.0), Some(0.30)), // 3: beaten by 0 on both
            (Some(30.0), Some(0.33)),   // 4: ties 0 exactly: neither beats the other
            (None, Some(0.9)),          // 5: no distance: not drawn, not on it
            (Some(4600.0), Some(0.36)), // 6: same distance as 2, fewer captures
        ]);
        assert_eq!(front(&t), vec![1, 0, 4, 2]);
    }
}
