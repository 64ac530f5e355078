//! The innermost loop of the gain field: for one angle θ_a and one row of
//! cells, add each cell's window sum Σ_{b ∈ window(u, w)} E_j(a, b).
//!
//! This is where the CPU spends nearly all its time (cells × sensors × N_θ
//! evaluations). The window of a cell depends on its index position u only
//! through m = ⌊u⌋ and one of three cases (see
//! [`window`](crate::fields::linespace::window)), so a [`WindowRow`] holds,
//! for one angle, the window sum of every (case, m): one lookup per cell.
//! Each case's sums are one prefix row minus itself shifted, so filling a
//! row costs a few vector passes over N_ρ entries, rebuilt per angle by each
//! band of cells while it stays in L1. On x86-64 with AVX2 the lookups run
//! eight cells at a time with gathers, chosen at run time; both paths
//! evaluate the same f32 expressions (no fused multiply-add), so their
//! results are bit-identical. Sums here are f32: the caller adds a few
//! angles at a time and carries the total in f64.

use crate::fields::linespace::{floor, middle_case};

/// One angle's window sums of one sensor, for every case and m, case-major.
pub(super) struct WindowRow {
    /// `3 × count` sums: case c, m at `c·count + (m − m_lo)`.
    data: Vec<f32>,
    /// The prefix row padded by clamping, so every case is a shifted difference.
    padded: Vec<f32>,
    count: usize,
    /// Per case, the shifts (of first and of end) into `padded`.
    shifts: [(usize, usize); 3],
    /// `padded[i]` is the prefix entry clamp(i + pad_first, 0, N_ρ).
    pad_first: i64,
    n_rho: u32,
    m_lo: f32,
    u_lo: f32,
    u_hi: f32,
    frac_w: f32,
}

impl WindowRow {
    /// An empty row for windows of radius `w` ≥ 0 (index units; a disc's
    /// radius, which the scenario checks is positive) over N_ρ = `n_rho`.
    pub fn new(n_rho: u32, w: f32) -> WindowRow {
        debug_assert!(w >= 0.0, "a window radius is not negative: {w}");
        // Outside [u_lo, u_hi] every window is empty, so u is clamped there.
        let (u_lo, u_hi) = (-w - 2.0, n_rho as f32 + w + 1.0);
        let (m_lo, m_hi) = (floor(u_lo), floor(u_hi));
        let count = (m_hi - m_lo) as usize + 1;
        let iw = floor(w);
        let (mid_first, mid_end) = middle_case(w);
        // Case (Δfirst, Δend): first = m − ⌊w⌋ + Δfirst, end = m + ⌊w⌋ + 1 + Δend.
        let cases = [(0, 0), (mid_first as usize, mid_end as usize), (1, 1)];
        let width = 2 * iw as usize + 1;
        let shifts = cases.map(|(df, de)| (df, width + de));
        WindowRow {
            data: vec![0.0; 3 * count],
            padded: vec![0.0; count + width + 2],
            count,
            shifts,
            pad_first: (m_lo - iw) as i64,
            n_rho,
            m_lo,
            u_lo,
            u_hi,
            frac_w: w - iw,
        }
    }

    /// Fills the sums from the angle's prefix row (N_ρ + 1 entries).
    pub fn fill(&mut self, prefix: &[f32]) {
        assert_eq!(prefix.len(), self.n_rho as usize + 1);
        let top = self.n_rho as i64;
        for (i, v) in self.padded.iter_mut().enumerate() {
            *v = prefix[(i as i64 + self.pad_first).clamp(0, top) as usize];
        }
        // first and end are clamped alike and end ≥ first before clamping,
        // so each sum is the prefix at clamp(end) minus the one at clamp(first).
        for (out, &(first, end)) in self.data.chunks_exact_mut(self.count).zip(&self.shifts) {
            let (lo, hi) = (&self.padded[first..], &self.padded[end..]);
            for ((o, &a), &b) in out.iter_mut().zip(hi).zip(lo) {
                *o = a - b;
            }
        }
    }
}

/// The per-row constants of the index position u = ((dx·cos + qy) + R)·inv − ½.
#[derive(Debug, Clone, Copy)]
pub(super) struct RowParams {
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
pub(super) fn add_window_sums(acc: &mut [f32], dxs: &[f32], p: RowParams, row: &WindowRow) {
    assert_eq!(acc.len(), dxs.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above), the lengths agree, and
            // every gathered index lies in the row's data by construction.
            done = unsafe { avx2::add_window_sums(acc, dxs, p, row) };
        }
    }
    let count = row.count as f32;
    for (sum, &dx) in acc[done..].iter_mut().zip(&dxs[done..]) {
        let u = (dx * p.cos + p.qy + p.radius) * p.inv_step - 0.5;
        let u = u.clamp(row.u_lo, row.u_hi);
        let m = floor(u);
        let f = u - m;
        let case = (f > row.frac_w) as u32 as f32 + (f + row.frac_w >= 1.0) as u32 as f32;
        *sum += row.data[((m - row.m_lo) + case * count) as usize];
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{RowParams, WindowRow};
    use std::arch::x86_64::*;

    /// Processes the longest multiple of 8 cells; returns how many it did.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn add_window_sums(
        acc: &mut [f32],
        dxs: &[f32],
        p: RowParams,
        t: &WindowRow,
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
        let (frac_w, one, count) = (
            _mm256_set1_ps(t.frac_w),
            _mm256_set1_ps(1.0),
            _mm256_set1_ps(t.count as f32),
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
                _mm256_sub_ps(m, m_lo),
                _mm256_mul_ps(_mm256_add_ps(above, wraps), count),
            );
            // SAFETY: 0 <= index < 3·count because u was clamped to the row.
            let v =
                unsafe { _mm256_i32gather_ps::<4>(t.data.as_ptr(), _mm256_cvttps_epi32(index)) };
            // SAFETY: as for the load above.
            unsafe {
                let a = _mm256_loadu_ps(acc.as_ptr().add(i));
                _mm256_storeu_ps(acc.as_mut_ptr().add(i), _mm256_add_ps(a, v));
            }
            i += 8;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::linespace::window;

    #[test]
    fn row_lookups_equal_direct_windows_on_both_paths() {
        let n_rho = 100u32;
        let n1 = n_rho as usize + 1;
        let prefix: Vec<f32> = (0..2 * n1)
            .map(|b| ((b * b) % 37) as f32 + b as f32)
            .collect();
        let dxs: Vec<f32> = (0..83).map(|i| -71.3 + i as f32 * 1.77).collect();
        for w in [0.0f32, 0.2, 0.5, 0.8, 5.5, 80.0, 150.0] {
            let mut table = WindowRow::new(n_rho, w);
            for (angle, cos, qy) in [(0usize, 0.3f32, 2.0f32), (1, -0.99, -30.0), (1, 1.0, 45.0)] {
                let row = &prefix[angle * n1..(angle + 1) * n1];
                table.fill(row);
                let p = RowParams {
                    cos,
                    qy,
                    radius: 50.0,
                    inv_step: 1.0,
                };
                let expect: Vec<f32> = dxs
                    .iter()
                    .map(|&dx| {
                        let u = (dx * cos + qy + 50.0) * 1.0 - 0.5;
                        let (first, end) = window(u, w, n_rho);
                        0.25 + (row[end as usize] - row[first as usize])
                    })
                    .collect();
                // The whole slice (AVX2 where present, then the scalar tail)
                // and one cell at a time (the scalar path alone).
                let mut got = vec![0.25f32; dxs.len()];
                add_window_sums(&mut got, &dxs, p, &table);
                assert_eq!(got, expect, "w={w} angle={angle}");
                let mut scalar = vec![0.25f32; dxs.len()];
                for (s, dx) in scalar.chunks_mut(1).zip(dxs.chunks(1)) {
                    add_window_sums(s, dx, p, &table);
                }
                assert_eq!(scalar, expect, "scalar w={w} angle={angle}");
            }
        }
    }
}
