//! The `fields` trace records of `sim --trace-fields`: at a map refresh,
//! the best gain per cell and the best P_R per cell, small enough that a
//! 1200 s game's trace stays a few MB.
//!
//! Each field is down-sampled to at most [`MAX_SAMPLES`] samples (a sample
//! is the largest value of a `step` × `step` block of cells, as the fields'
//! "best" already is a maximum), quantised to 8 bits over its own range
//! [lo, hi] — 0 where a sample has no value, else 1 + round(254 (v − lo) /
//! (hi − lo)) — then zlib-compressed and written as base64, row-major from
//! the grid's lower-left corner. Decoding: v = lo + (q − 1) / 254 · (hi − lo).

use crate::fields::FieldSet;
use base64::Engine as _;
use serde::Serialize;
use std::io::Write as _;

/// The most samples per field; a larger grid is down-sampled.
pub const MAX_SAMPLES: usize = 128 * 128;

/// How the `data` of a packed field is written (the record's `encoding`).
pub const ENCODING: &str = "u8-zlib-base64";

/// One field, quantised and compressed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PackedField {
    /// The smallest value (null when no sample has a value).
    pub lo: Option<f32>,
    /// The largest value (null when no sample has a value).
    pub hi: Option<f32>,
    /// The quantised samples, zlib-compressed, base64.
    pub data: String,
}

/// The `fields` trace record: the best gain and the best P_R per cell from
/// a map refresh on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldsRecord {
    /// Game time of the map refresh, s.
    pub t: f64,
    /// Grid cells per sample along each axis (1: every cell).
    pub step: usize,
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// How `data` is written: `u8-zlib-base64`.
    pub encoding: &'static str,
    /// The best gain over sensors per cell.
    pub gain: PackedField,
    /// The best P_R over tracks and sensors per cell.
    pub p_r: PackedField,
}

/// The down-sampling step for a grid of `nx` × `ny` cells: the smallest
/// whose blocks number at most [`MAX_SAMPLES`].
pub fn step_for(nx: usize, ny: usize) -> usize {
    (1..)
        .find(|s| nx.div_ceil(*s) * ny.div_ceil(*s) <= MAX_SAMPLES)
        .unwrap_or(1)
}

/// The largest value of each `step` × `step` block (NaN where none has a
/// value), and the sampled grid's size.
fn sample(values: &[f32], nx: usize, ny: usize, step: usize) -> (Vec<f32>, usize, usize) {
    let (sx, sy) = (nx.div_ceil(step), ny.div_ceil(step));
    let mut out = vec![f32::NAN; sx * sy];
    for (c, &v) in values.iter().enumerate() {
        if v.is_nan() {
            continue;
        }
        let (ix, iy) = (c % nx, c / nx);
        let slot = &mut out[(iy / step) * sx + ix / step];
        *slot = if slot.is_nan() { v } else { slot.max(v) };
    }
    (out, sx, sy)
}

/// One field's samples quantised, before compression.
#[derive(Debug, Clone, PartialEq)]
struct Quantised {
    range: Option<(f32, f32)>,
    bytes: Vec<u8>,
}

/// The fields of one map refresh, sampled and quantised: cheap to compare
/// with the last one written, so only a change is compressed and written.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    step: usize,
    nx: usize,
    ny: usize,
    gain: Quantised,
    p_r: Quantised,
}

impl Snapshot {
    /// The best gain and the best P_R of `fields`, sampled and quantised.
    pub fn of(fields: &FieldSet) -> Snapshot {
        let step = step_for(fields.nx, fields.ny);
        let (gain, nx, ny) = sample(&fields.best_gain(), fields.nx, fields.ny, step);
        let (p_r, _, _) = sample(&fields.best_p_r(), fields.nx, fields.ny, step);
        Snapshot {
            step,
            nx,
            ny,
            gain: quantise(&gain),
            p_r: quantise(&p_r),
        }
    }

    /// The `fields` record of this snapshot at time `t`.
    pub fn record(&self, t: f64) -> FieldsRecord {
        FieldsRecord {
            t,
            step: self.step,
            nx: self.nx,
            ny: self.ny,
            encoding: ENCODING,
            gain: pack(&self.gain),
            p_r: pack(&self.p_r),
        }
    }
}

/// Quantises samples over their range.
fn quantise(samples: &[f32]) -> Quantised {
    let (lo, hi) = samples
        .iter()
        .filter(|v| !v.is_nan())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let range = (lo <= hi).then_some((lo, hi));
    let bytes: Vec<u8> = samples
        .iter()
        .map(|&v| match range {
            _ if v.is_nan() => 0,
            Some((lo, hi)) if hi > lo => 1 + (254.0 * (v - lo) / (hi - lo)).round() as u8,
            _ => 255,
        })
        .collect();
    Quantised { range, bytes }
}

/// Compresses and encodes quantised samples.
fn pack(q: &Quantised) -> PackedField {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    // Writing to a Vec cannot fail.
    let _ = z.write_all(&q.bytes);
    let compressed = z.finish().unwrap_or_default();
    PackedField {
        lo: q.range.map(|r| r.0),
        hi: q.range.map(|r| r.1),
        data: base64::engine::general_purpose::STANDARD.encode(compressed),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read as _;

    fn unpack(p: &PackedField) -> Vec<u8> {
        let z = base64::engine::general_purpose::STANDARD
            .decode(&p.data)
            .unwrap();
        let mut out = Vec::new();
        flate2::read::ZlibDecoder::new(&z[..])
            .read_to_end(&mut out)
            .unwrap();
        out
    }

    #[test]
    fn samples_round_trip_within_a_quantum() {
        let values = [0.0, f32::NAN, 0.5, 1.0, 0.25, 0.75];
        let p = pack(&quantise(&values));
        assert_eq!((p.lo, p.hi), (Some(0.0), Some(1.0)));
        let q = unpack(&p);
        assert_eq!(q, vec![1, 0, 128, 255, 65, 192]);
        for (&v, &q) in values.iter().zip(&q) {
            if q > 0 {
                assert!((v - (q as f32 - 1.0) / 254.0).abs() <= 0.5 / 254.0 + 1e-6);
            }
        }
    }

    #[test]
    fn a_field_without_values_has_no_range() {
        let p = pack(&quantise(&[f32::NAN; 4]));
        assert_eq!((p.lo, p.hi), (None, None));
        assert_eq!(unpack(&p), vec![0; 4]);
    }

    #[test]
    fn large_grids_are_down_sampled_by_the_block_maximum() {
        assert_eq!(step_for(100, 75), 1);
        assert_eq!(step_for(512, 512), 4);
        let values = [1.0, 2.0, 3.0, f32::NAN, 5.0, 0.0];
        let (s, sx, sy) = sample(&values, 3, 2, 2);
        assert_eq!((sx, sy), (2, 1));
        assert_eq!(s, vec![5.0, 3.0]);
    }
}
