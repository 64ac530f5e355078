//! Per-track fields on the CPU: C-target masks, P_R and observation cells.

use crate::fields::cancel::Cancel;
use crate::fields::FieldProblem;
use rayon::prelude::*;

pub(super) struct TrackFields {
    pub p_r: Vec<f32>,
    pub ctarget: Vec<u8>,
    pub observation: Vec<u8>,
}

/// Stops early once `cancel` is set (the caller discards the result).
pub(super) fn track_fields(p: &FieldProblem, cancel: &Cancel) -> TrackFields {
    let cells = p.shape.len();
    let n_sensors = p.sensors.len();
    let mut p_r = vec![0f32; p.tracks.len() * n_sensors * cells];
    let mut ctarget = vec![0u8; p.tracks.len() * n_sensors * cells];
    let mut observation = vec![0u8; n_sensors * cells];
    // P_R and the cone depend on the sensor only through its radius: evaluate
    // once per distinct radius and mask per kind.
    let mut radii: Vec<f32> = p.sensors.iter().map(|s| s.radius).collect();
    radii.sort_by(f32::total_cmp);
    radii.dedup();
    for (t, cone) in p.tracks.iter().enumerate() {
        if cancel.is_cancelled() {
            break;
        }
        for &radius in &radii {
            let shape = p.cone_shape(radius);
            let (field, mask): (Vec<f32>, Vec<u8>) = (0..cells)
                .into_par_iter()
                .map(|i| {
                    let f = cone.to_frame(p.shape.centre_of(i));
                    (shape.p_r(f), (p.inside[i] != 0 && shape.contains(f)) as u8)
                })
                .unzip();
            for (j, s) in p
                .sensors
                .iter()
                .enumerate()
                .filter(|(_, s)| s.radius == radius)
            {
                let free = &p.free[s.kind.index()];
                let at = (t * n_sensors + j) * cells;
                let out = &mut p_r[at..at + cells];
                for ((o, &v), &f) in out.iter_mut().zip(&field).zip(free) {
                    *o = if f != 0 { v } else { f32::NAN };
                }
                ctarget[at..at + cells].copy_from_slice(&mask);
                if cone.partial {
                    let obs = &mut observation[j * cells..(j + 1) * cells];
                    for ((o, &v), &f) in obs.iter_mut().zip(&field).zip(free) {
                        *o |= (f != 0 && v > p.epsilon) as u8;
                    }
                }
            }
        }
    }
    TrackFields {
        p_r,
        ctarget,
        observation,
    }
}
