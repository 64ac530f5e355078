//! The innermost loop of the gain field: for one angle θ_a and one row of
//! cells, add each cell's window sum Σ_{b ∈ window(u, w)} E_j(a, b).
//!
//! This is where the CPU spends nearly all its time (cells × sensors × N_θ
//! evaluations). The window of a cell depends on its index position u only
//! through m = ⌊u⌋ and one of three cases (see
//! [`window`](crate::fields::linespace::window)), so a [`WindowTable`] holds,
//! per angle, the window sum for every (m, case): one lookup per cell. On
//! x86-64 with AVX2 the lookups run eight cells at a time with gathers, chosen
//! at run time; both paths evaluate the same f32 expressions (no fused
//! multiply-add), so their results are bit-identical. Sums here are f32:
//! the caller adds a few angles at a time and carries the total in f64.

use crate::fields::linespace::{floor, middle_case, window};

/// Window sums of one sensor for every angle, m and case.
pub(super) struct WindowTable {
    data: Vec<f32>,
    per_angle: usize,
    m_lo: f32,
    u_lo: f32,
    u_hi: f32,
    frac_w: f32,
}

impl WindowTable {
    /// Builds the table from the sensor's prefix sums over ρ (N_θ rows of
    /// N_ρ + 1) for the radius `w` in index units.
    pub fn new(prefix: &[f32], n_theta: usize, n_rho: u32, w: f32) -> WindowTable {
        let n1 = n_rho as usize + 1;
        // Outside [u_lo, u_hi] every window is empty, so u is clamped there.
        let (u_lo, u_hi) = (-w - 2.0, n_rho as f32 + w + 1.0);
        let (m_lo, m_hi) = (floor(u_lo), floor(u_hi));
        let count = (m_hi - m_lo) as usize + 1;
        let per_angle = 3 * count;
        let iw = floor(w);
        let (mid_first, mid_end) = middle_case(w);
        let cases = [(0.0, 0.0), (mid_first as f32, mid_end as f32), (1.0, 1.0)];
        let nf = n_rho as f32;
        let mut data = vec![0f32; n_theta * per_angle];
        for (a, out) in data.chunks_mut(per_angle).enumerate() {
            let row = &prefix[a * n1..(a + 1) * n1];
            for (i, slot) in out.chunks_mut(3).enumerate() {
                let m = m_lo + i as f32;
                for (v, &(df, de)) in slot.iter_mut().zip(&cases) {
                    let first = (m - iw + df).clamp(0.0, nf);
                    let end = (m + iw + 1.0 + de).clamp(0.0, nf).max(first);
                    *v = row[end as usize] - row[first as usize];
                }
            }
        }
        WindowTable {
            data,
            per_angle,
            m_lo,
            u_lo,
            u_hi,
            frac_w: w - iw,
        }
    }

    fn angle(&self, a: usize) -> &[f32] {
        &self.data[a * self.per_angle..(a + 1) * self.per_angle]
    }
}

/// The per-row constants of the index position u = ((dx·cos + qy) + R)·inv − ½.
#[derive(Debug, Clone, Copy)]
pub(super) struct RowParams {
    /// Angle index a.
    pub angle: usize,
    /// cos θ_a.
    pub cos: f32,
    /// (cell centre y − c.y)·sin θ_a for this row.
    pub qy: f32,
    /// R of the line space.
    pub radius: f32,
    /// N_ρ / 2R.
    pub inv_step: f32,
}

/// Adds to `acc[i]` the window sum of the cell with x offset `dxs[i]`.
pub(super) fn add_window_sums(acc: &mut [f32], dxs: &[f32], p: RowParams, table: &WindowTable) {
    assert_eq!(acc.len(), dxs.len());
    let sums = table.angle(p.angle);
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above), the lengths agree, and
            // every gathered index lies in the angle's slice by construction.
            done = unsafe { avx2::add_window_sums(acc, dxs, p, table, sums) };
        }
    }
    for (sum, &dx) in acc[done..].iter_mut().zip(&dxs[done..]) {
        let u = (dx * p.cos + p.qy + p.radius) * p.inv_step - 0.5;
        let u = u.clamp(table.u_lo, table.u_hi);
        let m = floor(u);
        let f = u - m;
        let case = (f > table.frac_w) as u32 + (f + table.frac_w >= 1.0) as u32;
        *sum += sums[3 * (m - table.m_lo) as usize + case as usize];
    }
}

/// Whether a table pays for itself: it holds 3 entries per index position and
/// is built once per sensor, while each cell evaluation saves one gather.
/// Measured: the table wins by about 13% at 256² cells, loses at 128².
pub(super) fn table_pays(cells: usize, n_rho: u32, w: f32) -> bool {
    cells >= 8 * 3 * (n_rho as usize + 2 * w as usize + 4)
}

/// Like [`add_window_sums`] without a table: two lookups in the prefix row
/// (N_ρ + 1 entries) per cell. For grids too small for a table to pay.
pub(super) fn add_window_sums_direct(
    acc: &mut [f32],
    dxs: &[f32],
    p: RowParams,
    row: &[f32],
    w: f32,
    n_rho: u32,
) {
    assert_eq!(acc.len(), dxs.len());
    assert_eq!(row.len(), n_rho as usize + 1);
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present, the lengths agree, and every gathered
            // index is clamped to [0, N_ρ].
            done = unsafe { avx2::add_window_sums_direct(acc, dxs, p, row, w, n_rho) };
        }
    }
    for (sum, &dx) in acc[done..].iter_mut().zip(&dxs[done..]) {
        let u = (dx * p.cos + p.qy + p.radius) * p.inv_step - 0.5;
        let (first, end) = window(u, w, n_rho);
        *sum += row[end as usize] - row[first as usize];
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{RowParams, WindowTable};
    use std::arch::x86_64::*;

    /// Processes the longest multiple of 8 cells; returns how many it did.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn add_window_sums(
        acc: &mut [f32],
        dxs: &[f32],
        p: RowParams,
        t: &WindowTable,
        sums: &[f32],
    ) -> usize {
        let n = acc.len() / 8 * 8;
        let (cos, qy) = (_mm256_set1_ps(p.cos), _mm256_set1_ps(p.qy));
        let (radius, inv, half) = (
            _mm256_set1_ps(p.radius),
            _mm256_set1_ps(p.inv_step),
            _mm256_set1_ps(0.5),
        );
        let (u_lo, u_hi, m_lo) = (
            _mm256_set1_ps(t.u_lo),
            _mm256_set1_ps(t.u_hi),
            _mm256_set1_ps(t.m_lo),
        );
        let (frac_w, one, three) = (
            _mm256_set1_ps(t.frac_w),
            _mm256_set1_ps(1.0),
            _mm256_set1_ps(3.0),
        );
        let mut i = 0;
        while i < n {
            // SAFETY: i + 8 <= n <= the length of acc and dxs.
            let dx = unsafe { _mm256_loadu_ps(dxs.as_ptr().add(i)) };
            // Same operation order as the scalar path.
            let q = _mm256_add_ps(_mm256_mul_ps(dx, cos), qy);
            let u = _mm256_sub_ps(_mm256_mul_ps(_mm256_add_ps(q, radius), inv), half);
            let u = _mm256_min_ps(_mm256_max_ps(u, u_lo), u_hi);
            let m = _mm256_floor_ps(u);
            let f = _mm256_sub_ps(u, m);
            let above = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(f, frac_w), one);
            let wraps = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GE_OQ>(_mm256_add_ps(f, frac_w), one),
                one,
            );
            let index = _mm256_add_ps(
                _mm256_mul_ps(_mm256_sub_ps(m, m_lo), three),
                _mm256_add_ps(above, wraps),
            );
            // SAFETY: 0 <= index < sums.len() because u was clamped to the table.
            let v = unsafe { _mm256_i32gather_ps::<4>(sums.as_ptr(), _mm256_cvttps_epi32(index)) };
            // SAFETY: as for the load above.
            unsafe {
                let a = _mm256_loadu_ps(acc.as_ptr().add(i));
                _mm256_storeu_ps(acc.as_mut_ptr().add(i), _mm256_add_ps(a, v));
            }
            i += 8;
        }
        n
    }

    /// The two-lookup kernel; returns how many cells it did (a multiple of 8).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn add_window_sums_direct(
        acc: &mut [f32],
        dxs: &[f32],
        p: RowParams,
        row: &[f32],
        w: f32,
        n_rho: u32,
    ) -> usize {
        let n = acc.len() / 8 * 8;
        let (cos, qy) = (_mm256_set1_ps(p.cos), _mm256_set1_ps(p.qy));
        let (radius, inv, half) = (
            _mm256_set1_ps(p.radius),
            _mm256_set1_ps(p.inv_step),
            _mm256_set1_ps(0.5),
        );
        let iw = crate::fields::linespace::floor(w);
        let (iw, frac_w) = (_mm256_set1_ps(iw), _mm256_set1_ps(w - iw));
        let (zero, one, top) = (
            _mm256_setzero_ps(),
            _mm256_set1_ps(1.0),
            _mm256_set1_ps(n_rho as f32),
        );
        let mut i = 0;
        while i < n {
            // SAFETY: i + 8 <= n <= the length of acc and dxs.
            let dx = unsafe { _mm256_loadu_ps(dxs.as_ptr().add(i)) };
            let q = _mm256_add_ps(_mm256_mul_ps(dx, cos), qy);
            let u = _mm256_sub_ps(_mm256_mul_ps(_mm256_add_ps(q, radius), inv), half);
            let m = _mm256_floor_ps(u);
            let f = _mm256_sub_ps(u, m);
            let above = _mm256_and_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(f, frac_w), one);
            let wraps = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GE_OQ>(_mm256_add_ps(f, frac_w), one),
                one,
            );
            // Same expressions as linespace::window.
            let first = _mm256_add_ps(_mm256_sub_ps(m, iw), above);
            let end = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(m, iw), one), wraps);
            let first = _mm256_min_ps(_mm256_max_ps(first, zero), top);
            let end = _mm256_max_ps(_mm256_min_ps(_mm256_max_ps(end, zero), top), first);
            // SAFETY: both indices are clamped to [0, N_ρ]; row has N_ρ + 1 entries.
            let (pf, pe) = unsafe {
                (
                    _mm256_i32gather_ps::<4>(row.as_ptr(), _mm256_cvttps_epi32(first)),
                    _mm256_i32gather_ps::<4>(row.as_ptr(), _mm256_cvttps_epi32(end)),
                )
            };
            // SAFETY: as for the load above.
            unsafe {
                let a = _mm256_loadu_ps(acc.as_ptr().add(i));
                _mm256_storeu_ps(
                    acc.as_mut_ptr().add(i),
                    _mm256_add_ps(a, _mm256_sub_ps(pe, pf)),
                );
            }
            i += 8;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_lookups_equal_direct_windows_on_both_paths() {
        let n_rho = 100u32;
        let n1 = n_rho as usize + 1;
        let prefix: Vec<f32> = (0..2 * n1)
            .map(|b| ((b * b) % 37) as f32 + b as f32)
            .collect();
        let dxs: Vec<f32> = (0..83).map(|i| -71.3 + i as f32 * 1.77).collect();
        for w in [0.2f32, 0.5, 0.8, 5.5, 80.0] {
            let table = WindowTable::new(&prefix, 2, n_rho, w);
            for (angle, cos, qy) in [(0usize, 0.3f32, 2.0f32), (1, -0.99, -30.0), (1, 1.0, 45.0)] {
                let p = RowParams {
                    angle,
                    cos,
                    qy,
                    radius: 50.0,
                    inv_step: 1.0,
                };
                let mut got = vec![0.25f32; dxs.len()];
                add_window_sums(&mut got, &dxs, p, &table);
                let row = &prefix[angle * n1..(angle + 1) * n1];
                let expect: Vec<f32> = dxs
                    .iter()
                    .map(|&dx| {
                        let u = (dx * cos + qy + 50.0) * 1.0 - 0.5;
                        let (first, end) = window(u, w, n_rho);
                        0.25 + (row[end as usize] - row[first as usize])
                    })
                    .collect();
                assert_eq!(got, expect, "w={w} angle={angle}");
                let mut direct = vec![0.25f32; dxs.len()];
                add_window_sums_direct(&mut direct, &dxs, p, row, w, n_rho);
                assert_eq!(direct, expect, "direct w={w} angle={angle}");
            }
        }
    }
}
