//! Track coverage on the CPU: line depths, P_S^k, gain fields, area coverage.

use crate::fields::FieldProblem;
use rayon::prelude::*;

/// Rows of cells handled by one task: small enough to spread a few sensors
/// over the cores, large enough that the per-task tables amortise.
const BAND_ROWS: usize = 16;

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
    let covered: f64 = (0..p.lines.n_theta as usize)
        .into_par_iter()
        .map(|a| {
            let [first, end] = p.lines.meets[a];
            (first as usize..end as usize)
                .filter(|&b| depth[a * n + b] >= k)
                .map(|b| p.lines.weight(a, b) as f64)
                .sum::<f64>()
        })
        .sum();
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
        let mut sum = 0.0f32;
        for b in 0..n {
            let bu = b as u32;
            let others = depth[a * n + b] as i32 - (bu >= hf && bu < he) as i32;
            if bu >= mf && bu < me {
                let w = p.lines.weight(a, b);
                if others == k - 1 {
                    sum += w;
                } else if others >= k {
                    base += w as f64;
                }
            }
            row[b + 1] = sum;
        }
    }
    ExcludedTables { base, prefix }
}

/// G_j(x) for every sensor j and cell x; NaN off j's free cells.
pub(super) fn gain_fields(p: &FieldProblem, depth: &[u16], p_now: f64) -> Vec<f32> {
    let cells = p.shape.len();
    let nx = p.shape.nx;
    let mut gain = vec![0f32; p.sensors.len() * cells];
    let c = p.lines.centre;
    // Offsets of the cell centres from c, exactly as LineSpace::project forms them.
    let dxs: Vec<f32> = (0..nx).map(|ix| p.shape.centre(ix, 0).x - c.x).collect();
    let dys: Vec<f32> = (0..p.shape.ny)
        .map(|iy| p.shape.centre(0, iy).y - c.y)
        .collect();
    gain.par_chunks_mut(cells)
        .enumerate()
        .for_each(|(j, field)| {
            let tables = excluded_tables(p, depth, j);
            let sensor = &p.sensors[j];
            let free = &p.free[sensor.kind.index()];
            let w = sensor.radius * p.lines.inv_step;
            field
                .par_chunks_mut(BAND_ROWS * nx)
                .enumerate()
                .for_each(|(band, out)| {
                    let iy0 = band * BAND_ROWS;
                    let rows = out.len() / nx;
                    let mut acc = vec![0f32; out.len()];
                    let mut lo = vec![0f32; nx];
                    let n1 = p.lines.n_rho as usize + 1;
                    for a in 0..p.lines.n_theta as usize {
                        let row = &tables.prefix[a * n1..(a + 1) * n1];
                        let (cos, sin) = (p.lines.cos[a], p.lines.sin[a]);
                        for r in 0..rows {
                            let qy = dys[iy0 + r] * sin;
                            // Index positions first (vectorisable), then the gathers.
                            for (l, dx) in lo.iter_mut().zip(&dxs) {
                                *l = p.lines.index_position(dx * cos + qy);
                            }
                            let acc_row = &mut acc[r * nx..(r + 1) * nx];
                            for (sum, &u) in acc_row.iter_mut().zip(&lo) {
                                let (first, end) = p.lines.span(u - w, u + w);
                                *sum += row[end as usize] - row[first as usize];
                            }
                        }
                    }
                    let total = p.lines.total_weight;
                    for (i, (g, sum)) in out.iter_mut().zip(&acc).enumerate() {
                        let cell = iy0 * nx + i;
                        *g = if free[cell] != 0 {
                            ((tables.base + *sum as f64) / total - p_now) as f32
                        } else {
                            f32::NAN
                        };
                    }
                });
        });
    gain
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
