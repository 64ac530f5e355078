//! Track coverage on the CPU: line depths, P_S^k, gain fields, area coverage.

use super::window::{add_window_sums, RowParams, WindowRow};
use crate::fields::cancel::Cancel;
use crate::fields::FieldProblem;
use rayon::prelude::*;

/// Largest band of cells one task accumulates: its sums stay in L1/L2
/// beside the current angle's window row (measured best of 2k–128k cells
/// with f32 sums).
const MAX_BAND_CELLS: usize = 4096;

/// Angles whose window sums are added in f32 before the running total
/// (f64) takes them: few enough that each block sum rounds once or twice,
/// many enough that the f64 pass costs little.
const ANGLE_BLOCK: usize = 8;

/// Rows per task. Each task fills the sensor's window row of every angle
/// once, so bands are as tall as the cores and cache allow: just enough
/// bands per sensor to keep every core busy.
fn band_rows(nx: usize, ny: usize, n_sensors: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    let bands_per_sensor = (2 * threads).div_ceil(n_sensors.max(1)).max(1);
    let rows = ny.div_ceil(bands_per_sensor);
    rows.min((MAX_BAND_CELLS / nx.max(1)).max(1)).max(1)
}

/// depth(a, b): how many discs meet line (a, b), row-major over (a, b).
pub(super) fn line_depths(p: &FieldProblem) -> Vec<u16> {
    let n = p.lines.n_rho as usize;
    let mut depth = vec![0u16; p.lines.n_theta as usize * n];
    depth.par_chunks_mut(n).enumerate().for_each(|(a, row)| {
        let mut diff = vec![0i32; n + 1];
        for s in &p.sensors {
            let (first, end) = p.lines.disc_span(a, s.position, s.radius);
            diff[first as usize] += 1;
            diff[end as usize] -= 1;
        }
        let mut running = 0i32;
        for (d, delta) in row.iter_mut().zip(&diff) {
            running += delta;
            *d = running as u16;
        }
    });
    depth
}

/// P_S^k = Σ_{meets S} w·[depth ≥ k] / Σ_{meets S} w.
pub(super) fn p_track_k(p: &FieldProblem, depth: &[u16]) -> f64 {
    let n = p.lines.n_rho as usize;
    let k = p.k as u16;
    // Per-angle sums in parallel, then one sequential sum: the same order on
    // every run, whatever rayon's work splitting.
    let per_angle: Vec<f64> = (0..p.lines.n_theta as usize)
        .into_par_iter()
        .map(|a| {
            let [first, end] = p.lines.meets[a];
            (first as usize..end as usize)
                .filter(|&b| depth[a * n + b] >= k)
                .map(|b| p.lines.weight(a, b) as f64)
                .sum::<f64>()
        })
        .collect();
    let covered: f64 = per_angle.iter().sum();
    covered / p.lines.total_weight
}

/// SPEC §4's per-sensor tables: base_j and, per θ, the prefix sums over ρ of
/// E_j = [meets S]·w·[depth − h_j = k − 1].
struct ExcludedTables {
    base: f64,
    /// n_theta rows of n_rho + 1 prefix sums.
    prefix: Vec<f32>,
}

fn excluded_tables(p: &FieldProblem, depth: &[u16], j: usize) -> ExcludedTables {
    let n = p.lines.n_rho as usize;
    let k = p.k as i32;
    let s = &p.sensors[j];
    let mut prefix = vec![0f32; p.lines.n_theta as usize * (n + 1)];
    let mut base = 0.0f64;
    for (a, row) in prefix.chunks_mut(n + 1).enumerate() {
        let (hf, he) = p.lines.disc_span(a, s.position, s.radius);
        let [mf, me] = p.lines.meets[a];
        // Accumulated in f64 and rounded once per entry: exact for unit
        // weights (integers below 2²⁴), one rounding otherwise.
        let mut sum = 0.0f64;
        for b in 0..n {
            let bu = b as u32;
            let others = depth[a * n + b] as i32 - (bu >= hf && bu < he) as i32;
            if bu >= mf && bu < me {
                let w = p.lines.weight(a, b);
                if others == k - 1 {
                    sum += w as f64;
                } else if others >= k {
                    base += w as f64;
                }
            }
            row[b + 1] = sum as f32;
        }
    }
    ExcludedTables { base, prefix }
}

/// G_j(x) for every sensor j and cell x; NaN off j's free cells.
/// Once `cancel` is set, remaining bands are skipped (the caller discards the result).
pub(super) fn gain_fields(
    p: &FieldProblem,
    depth: &[u16],
    p_now: f64,
    cancel: &Cancel,
) -> Vec<f32> {
    let cells = p.shape.len();
    let mut gain = vec![0f32; p.sensors.len() * cells];
    let offsets = CentreOffsets::new(p);
    let band = band_rows(p.shape.nx, p.shape.ny, p.sensors.len());
    gain.par_chunks_mut(cells)
        .enumerate()
        .for_each(|(j, field)| {
            if cancel.is_cancelled() {
                return;
            }
            sensor_gain(p, depth, p_now, cancel, j, &offsets, band, field);
        });
    gain
}

/// Offsets of the cell centres from the line space's centre c, per column
/// (x) and per row (y), exactly as LineSpace::project forms them.
struct CentreOffsets {
    /// Per column, and on past the grid's last column to a multiple of 8
    /// ([`padded_width`]): the kernel runs whole rows eight cells at a time
    /// and the sums of the extra cells are dropped.
    dxs: Vec<f32>,
    dys: Vec<f32>,
}

/// Columns of a row as the kernel runs it: nx rounded up to a multiple of 8.
fn padded_width(nx: usize) -> usize {
    nx.next_multiple_of(8)
}

impl CentreOffsets {
    fn new(p: &FieldProblem) -> CentreOffsets {
        let c = p.lines.centre;
        let dxs = (0..padded_width(p.shape.nx))
            .map(|ix| p.shape.centre(ix, 0).x - c.x)
            .collect();
        let dys = (0..p.shape.ny)
            .map(|iy| p.shape.centre(0, iy).y - c.y)
            .collect();
        CentreOffsets { dxs, dys }
    }
}

/// One sensor's excluded-depth tables and its radius: what every band of
/// its gain field reads.
struct SensorWindows {
    tables: ExcludedTables,
    /// The sensor's radius in ρ index units.
    w: f32,
}

/// Sensor j's gain field, `field` (one value per cell), band by band in parallel.
#[allow(clippy::too_many_arguments)] // the field's inputs, passed through from gain_fields
fn sensor_gain(
    p: &FieldProblem,
    depth: &[u16],
    p_now: f64,
    cancel: &Cancel,
    j: usize,
    offsets: &CentreOffsets,
    band: usize,
    field: &mut [f32],
) {
    let nx = p.shape.nx;
    let sensor = &p.sensors[j];
    let tables = excluded_tables(p, depth, j);
    let w = sensor.radius * p.lines.inv_step;
    let sums = SensorWindows { tables, w };
    let free = &p.free[sensor.kind.index()];
    field
        .par_chunks_mut(band * nx)
        .enumerate()
        .for_each(|(index, out)| {
            if cancel.is_cancelled() {
                return;
            }
            let iy0 = index * band;
            let acc = band_sums(p, &sums, offsets, iy0, out.len() / nx);
            let total = p.lines.total_weight;
            let free = &free[iy0 * nx..iy0 * nx + out.len()];
            let rows = out.chunks_mut(nx).zip(free.chunks(nx));
            for ((out, free), acc) in rows.zip(acc.chunks(padded_width(nx))) {
                for ((g, &free), sum) in out.iter_mut().zip(free).zip(acc) {
                    *g = if free != 0 {
                        ((sums.tables.base + *sum) / total - p_now) as f32
                    } else {
                        f32::NAN
                    };
                }
            }
        });
}

/// Σ over all angles of the window sums of the cells of `rows` grid rows
/// from row `iy0`, [`padded_width`] per row. ANGLE_BLOCK angles at a time
/// are added in f32 (the fast lookups), carried into f64 between blocks: no
/// rounding drift over N_θ angles, exact for unit weights. Each angle's
/// window row is filled here, so it stays in cache while the band reads it.
fn band_sums(
    p: &FieldProblem,
    sums: &SensorWindows,
    offsets: &CentreOffsets,
    iy0: usize,
    rows: usize,
) -> Vec<f64> {
    let width = padded_width(p.shape.nx);
    let mut acc = vec![0f64; rows * width];
    let mut part = vec![0f32; rows * width];
    let n_theta = p.lines.n_theta as usize;
    let n1 = p.lines.n_rho as usize + 1;
    let mut window_row = WindowRow::new(p.lines.n_rho, sums.w);
    for a in 0..n_theta {
        window_row.fill(&sums.tables.prefix[a * n1..(a + 1) * n1]);
        for (r, acc_row) in part.chunks_mut(width).enumerate() {
            let params = RowParams {
                cos: p.lines.cos[a],
                qy: offsets.dys[iy0 + r] * p.lines.sin[a],
                radius: p.lines.radius,
                inv_step: p.lines.inv_step,
            };
            add_window_sums(acc_row, &offsets.dxs, params, &window_row);
        }
        if (a + 1) % ANGLE_BLOCK == 0 || a + 1 == n_theta {
            for (sum, block) in acc.iter_mut().zip(part.iter_mut()) {
                *sum += *block as f64;
                *block = 0.0;
            }
        }
    }
    acc
}

/// Share of target-free cells whose centre is within some sensor's radius.
pub(super) fn area_coverage(p: &FieldProblem) -> f64 {
    let (covered, total) = (0..p.shape.len())
        .into_par_iter()
        .filter(|&i| p.target_free[i] != 0)
        .map(|i| {
            let x = p.shape.centre_of(i);
            let hit = p
                .sensors
                .iter()
                .any(|s| (x - s.position).length_squared() <= s.radius * s.radius);
            (hit as u64, 1u64)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    if total == 0 {
        0.0
    } else {
        covered as f64 / total as f64
    }
}
