//! The host's share of the track fields: the device gives, per (track,
//! distinct radius) plane, P_R hit counts and C-target bits; this expands each
//! plane into every sensor of that radius, straight into the output arrays
//! (`[track][sensor][cell]`), writing each output once.
//!
//! P_R is `hits / (N_s·N_δ)` in f32, the very division `ConeShape::p_r` does,
//! NaN where the cell is not free for the sensor's kind; observation cells
//! are the free cells with P_R > ε for some partially observed track, as in
//! the CPU backend. Bit masks expand a byte of bits at a time through a table.

use super::inputs::Radii;
use super::resources::SizeKey;
use crate::fields::FieldProblem;
use rayon::prelude::*;

/// The per-(track, sensor) outputs of a call.
pub(super) struct TrackFields {
    pub p_r: Vec<f32>,
    pub ctarget: Vec<u8>,
    pub observation: Vec<u8>,
}

/// Expands the planes `hits` and `bits` (laid out by `key`) of `problem`.
pub(super) fn track_fields(
    problem: &FieldProblem,
    radii: &Radii,
    key: SizeKey,
    hits: &[u32],
    bits: &[u32],
) -> TrackFields {
    let cells = problem.shape.len();
    let (n_sensors, n_radii) = (problem.sensors.len(), radii.values.len());
    let (hit_words, words) = (key.hit_words() as usize, key.words() as usize);
    let n = (problem.cone.n_offsets * problem.cone.n_angles) as f32;
    let plane = |t: usize, j: usize| t * n_radii + radii.of_sensor[j] as usize;
    let free = |j: usize| &problem.free[problem.sensors[j].kind.index()][..];
    let counts = |p: usize| &hits[p * hit_words..(p + 1) * hit_words];
    let pairs = problem.tracks.len() * n_sensors;
    let mut p_r = vec![0f32; pairs * cells];
    let mut ctarget = vec![0u8; pairs * cells];
    if cells > 0 {
        (p_r.par_chunks_mut(cells).zip(ctarget.par_chunks_mut(cells)))
            .enumerate()
            .for_each(|(pair, (p_r, ctarget))| {
                let (t, j) = (pair / n_sensors, pair % n_sensors);
                let p = plane(t, j);
                let free = free(j);
                for_each_count(counts(p), key.hits_packed, p_r, |o, i, h| {
                    *o = if free[i] != 0 { h as f32 / n } else { f32::NAN };
                });
                expand_bits(&bits[p * words..(p + 1) * words], ctarget);
            });
    }
    let mut observation = vec![0u8; n_sensors * cells];
    if cells > 0 {
        let eps = problem.epsilon;
        (observation.par_chunks_mut(cells).enumerate()).for_each(|(j, obs)| {
            let free = free(j);
            for (t, _) in (problem.tracks.iter().enumerate()).filter(|(_, c)| c.partial) {
                for_each_count(counts(plane(t, j)), key.hits_packed, obs, |o, i, h| {
                    *o |= (free[i] != 0 && h as f32 / n > eps) as u8;
                });
            }
        });
    }
    TrackFields {
        p_r,
        ctarget,
        observation,
    }
}

/// Calls `f(out[i], i, count of cell i)` for every cell of `out`, reading the
/// counts from `words`: two 16-bit counts to a word (low half first) when
/// `packed`, else one per word.
fn for_each_count<T>(
    words: &[u32],
    packed: bool,
    out: &mut [T],
    mut f: impl FnMut(&mut T, usize, u32),
) {
    if packed {
        for (k, (pair, &w)) in out.chunks_mut(2).zip(words).enumerate() {
            for (h, o) in pair.iter_mut().enumerate() {
                f(o, 2 * k + h, (w >> (16 * h)) & 0xffff);
            }
        }
    } else {
        for (i, (o, &w)) in out.iter_mut().zip(words).enumerate() {
            f(o, i, w);
        }
    }
}

/// Byte `b` of bits spread to eight 0/1 bytes, bit i in byte i (little-endian).
const SPREAD: [u64; 256] = {
    let mut table = [0u64; 256];
    let mut b = 0;
    while b < 256 {
        let mut i = 0;
        while i < 8 {
            if (b >> i) & 1 == 1 {
                table[b] |= 1 << (8 * i);
            }
            i += 1;
        }
        b += 1;
    }
    table
};

/// Expands bits (32 cells to a word, cell c at bit c % 32 of word c / 32)
/// into one 0/1 byte per cell of `out`, eight cells at a time.
fn expand_bits(words: &[u32], out: &mut [u8]) {
    let last = words.get(out.len() / 32).copied();
    let mut chunks = out.chunks_exact_mut(32);
    for (chunk, &w) in (&mut chunks).zip(words) {
        for (k, eight) in chunk.chunks_exact_mut(8).enumerate() {
            eight.copy_from_slice(&SPREAD[((w >> (8 * k)) & 0xff) as usize].to_le_bytes());
        }
    }
    let tail = chunks.into_remainder();
    if let Some(w) = last.filter(|_| !tail.is_empty()) {
        for (i, o) in tail.iter_mut().enumerate() {
            *o = ((w >> i) & 1) as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_expand_by_rows_of_whole_words() {
        // 33 cells: two words, the second one's bit 0 is cell 32.
        let words: [u32; 2] = [0b101 | 1 << 31, 1];
        let mut bytes = [7u8; 33];
        expand_bits(&words, &mut bytes);
        let on: Vec<usize> = (0..33).filter(|&i| bytes[i] == 1).collect();
        assert_eq!(on, vec![0, 2, 31, 32]);
        assert!(bytes.iter().all(|&b| b <= 1));
        // Every bit position of a full word, against the bit-by-bit rule.
        let words: Vec<u32> = (0..40u32).map(|i| i.wrapping_mul(0x9e37_79b9)).collect();
        let mut bytes = vec![9u8; 40 * 32 - 5];
        expand_bits(&words, &mut bytes);
        for (c, &b) in bytes.iter().enumerate() {
            assert_eq!(b as u32, (words[c / 32] >> (c % 32)) & 1, "cell {c}");
        }
    }

    #[test]
    fn packed_counts_are_low_half_first() {
        let words = [3 | 5 << 16, 7];
        let mut got = [0u32; 3];
        for_each_count(&words, true, &mut got, |o, _, h| *o = h);
        assert_eq!(got, [3, 5, 7]);
        for_each_count(&words, false, &mut got[..2], |o, _, h| *o = h);
        assert_eq!(got[..2], [words[0], 7]);
    }
}
