//! C-target cones and the P_R field (SPEC §5, Definition 7, Proposition 1).
//!
//! From a track's least-squares line this module builds the frame F (origin o
//! at the last detection's projection, ŷ forward, x̂ = ŷ turned by −90°), the
//! cone {y ≥ 0, |x| ≤ a_j + y·tan β} for a sensor of radius r_j, and the
//! hypothesis rays whose share within r_j of a point is P_R. The per-point
//! formulas here are the reference the backends evaluate over the grid.

use crate::tracking::{Observation, Track};
use crate::world::ConeParams;
use glam::Vec2;

/// The C-target geometry of one track, independent of the sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackCone {
    /// Target id of the track.
    pub target: u64,
    /// Apex o: the last detection projected on the LSQ line.
    pub origin: Vec2,
    /// ŷ: unit direction of travel along the line.
    pub axis: Vec2,
    /// Whether the track is partially observed (k − 1 distinct sensors).
    pub partial: bool,
    /// Estimated target speed v̂ along the line.
    pub speed: f32,
    /// Time of the last detection.
    pub last_time: f64,
}

impl TrackCone {
    /// The cone of `track` for detection count `k`, or `None` without a line.
    pub fn from_track(track: &Track, k: u32) -> Option<TrackCone> {
        let line = track.line()?;
        Some(TrackCone {
            target: track.target,
            origin: line.origin.as_vec2(),
            axis: line.direction.as_vec2(),
            partial: track.observation(k) == Observation::Partial,
            speed: line.speed as f32,
            last_time: line.last_time,
        })
    }

    /// x̂ = ŷ rotated by −90°.
    pub fn x_axis(&self) -> Vec2 {
        Vec2::new(self.axis.y, -self.axis.x)
    }

    /// Coordinates of `p` in the frame F.
    #[inline(always)]
    pub fn to_frame(&self, p: Vec2) -> Vec2 {
        let d = p - self.origin;
        Vec2::new(
            d.x * self.axis.y - d.y * self.axis.x,
            d.x * self.axis.x + d.y * self.axis.y,
        )
    }
}

/// The cone and hypothesis grid for one sensor radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeShape {
    /// Apex half-width a_j.
    pub half_width: f32,
    /// Half-angle β.
    pub half_angle: f32,
    /// Sensing radius r_j the hypotheses are tested against.
    pub radius: f32,
    /// Hypothesis ray offsets N_s across the apex.
    pub n_offsets: u32,
    /// Hypothesis angles N_δ across the cone, per offset.
    pub n_angles: u32,
}

impl ConeShape {
    /// a_j = ε·r_j and β from the scenario (or their overrides).
    pub fn new(params: &ConeParams, epsilon: f32, radius: f32) -> ConeShape {
        ConeShape {
            half_width: params.apex_half_width.unwrap_or(epsilon * radius),
            half_angle: params.half_angle,
            radius,
            n_offsets: params.n_offsets,
            n_angles: params.n_angles,
        }
    }

    /// Whether the frame point `f` = (x, y) lies in the C-target cone.
    #[inline(always)]
    pub fn contains(&self, f: Vec2) -> bool {
        f.y >= 0.0 && f.x.abs() <= self.half_width + f.y * self.half_angle.tan()
    }

    /// The hypothesis (s, δ) with indices (i, m), at the midpoints of the
    /// N_s × N_δ grid over [−a, a] × [−β, β].
    #[inline(always)]
    pub fn hypothesis(&self, i: u32, m: u32) -> (f32, f32) {
        let s =
            -self.half_width + (i as f32 + 0.5) * (2.0 * self.half_width / self.n_offsets as f32);
        let d =
            -self.half_angle + (m as f32 + 0.5) * (2.0 * self.half_angle / self.n_angles as f32);
        (s, d)
    }

    /// P_R at frame point `f`: the share of hypothesis rays passing within r.
    /// Over many points, [`ConeShape::rays`] once and [`HypothesisRays::p_r`]
    /// per point give the same numbers without the per-point trigonometry.
    pub fn p_r(&self, f: Vec2) -> f32 {
        self.rays().p_r(f)
    }

    /// The hypothesis rays, their trigonometry done once.
    pub fn rays(&self) -> HypothesisRays {
        HypothesisRays {
            radius: self.radius,
            half_width: self.half_width,
            tan_half_angle: self.half_angle.tan(),
            offsets: (0..self.n_offsets)
                .map(|i| self.hypothesis(i, 0).0)
                .collect(),
            directions: (0..self.n_angles)
                .map(|m| {
                    let (_, delta) = self.hypothesis(0, m);
                    // ŷ rotated by δ, in frame coordinates.
                    (-delta.sin(), delta.cos())
                })
                .collect(),
        }
    }
}

/// A [`ConeShape`]'s N_s × N_δ hypothesis rays: the offsets s across the
/// apex and the directions (−sin δ, cos δ), for P_R at many points.
#[derive(Debug, Clone, PartialEq)]
pub struct HypothesisRays {
    radius: f32,
    half_width: f32,
    tan_half_angle: f32,
    offsets: Vec<f32>,
    directions: Vec<(f32, f32)>,
}

impl HypothesisRays {
    /// P_R at frame point `f`: the share of the rays passing within r.
    pub fn p_r(&self, f: Vec2) -> f32 {
        let r = self.radius;
        // No ray point has y < 0 or |x| > a + y·tan β, so a point farther than r
        // from that region sees none of them.
        let reach = self.half_width + (f.y + r).max(0.0) * self.tan_half_angle + r;
        if f.y < -r || f.x.abs() > reach {
            return 0.0;
        }
        let r2 = r * r;
        let mut hits = 0u32;
        for &(dx, dy) in &self.directions {
            for &s in &self.offsets {
                let (vx, vy) = (f.x - s, f.y);
                let t = vx * dx + vy * dy;
                let dist2 = if t < 0.0 {
                    vx * vx + vy * vy
                } else {
                    let c = vx * dy - vy * dx;
                    c * c
                };
                hits += (dist2 <= r2) as u32;
            }
        }
        hits as f32 / (self.offsets.len() * self.directions.len()) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape() -> ConeShape {
        ConeShape {
            half_width: 1.0,
            half_angle: 0.3,
            radius: 5.0,
            n_offsets: 9,
            n_angles: 17,
        }
    }

    #[test]
    fn frame_axes_follow_the_spec() {
        let cone = TrackCone {
            target: 0,
            origin: Vec2::new(1.0, 1.0),
            axis: Vec2::new(0.0, 1.0),
            partial: true,
            speed: 1.0,
            last_time: 0.0,
        };
        assert_eq!(cone.x_axis(), Vec2::new(1.0, 0.0));
        assert_eq!(cone.to_frame(Vec2::new(3.0, 4.0)), Vec2::new(2.0, 3.0));
    }

    #[test]
    fn p_r_is_one_at_apex_and_zero_behind() {
        let s = shape();
        assert_eq!(s.p_r(Vec2::ZERO), 1.0);
        assert_eq!(s.p_r(Vec2::new(0.0, -6.0)), 0.0);
        assert_eq!(s.p_r(Vec2::new(50.0, 10.0)), 0.0);
    }
}
