//! Tracks: the detections of one target so far, and the least-squares line
//! through them (SPEC §5).
//!
//! This module holds the measured data and its line fit only. The C-target
//! cone and the P_R field built on the line live in `fields::ctarget`.

use glam::{DVec2, Vec2};
use serde::Serialize;

/// One detection: which sensor saw the target, where and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Time of the detection (s).
    pub t: f64,
    /// Measured target position (noisy in the game).
    pub position: Vec2,
    /// Id (index) of the detecting sensor.
    pub sensor: usize,
}

/// The detections of one target, in time order, one per sensor at most.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Target id as given by the scenario or the game.
    pub target: u64,
    /// Detections in time order (two sensors may share an instant).
    pub detections: Vec<Detection>,
}

/// Total-least-squares line through a track's detections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackLine {
    /// Projection of the last detection on the line: the C-target apex o.
    pub origin: DVec2,
    /// Unit direction, oriented from the first detection towards the last (ŷ).
    pub direction: DVec2,
    /// Estimated target speed along the line (distance over time, first to last).
    pub speed: f64,
    /// Time of the last detection.
    pub last_time: f64,
}

/// How well a target is observed: the rule of SPEC §5 on the number of
/// distinct sensors that detected it. Ordered: `Detected < Partial < Full`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Observation {
    /// Fewer than k−1 distinct sensors.
    Detected,
    /// Partially observed: exactly k−1 distinct sensors (k ≥ 2); its
    /// C-target is where the k-th detection may come from.
    Partial,
    /// Fully observed: at least k distinct sensors.
    Full,
}

impl Observation {
    /// Whether the detection that made the count of distinct sensors
    /// `distinct` is the k-th: the one that makes a track fully observed
    /// (SPEC §5), and the one an investigation is sent for (SPEC §6). The
    /// one rule: the truth's count, a track's count and the rewards all ask
    /// it here.
    pub fn is_kth(distinct: usize, k: u32) -> bool {
        distinct == k as usize
    }

    /// The observation of a target detected by `distinct` sensors, k needed.
    pub fn of(distinct: usize, k: u32) -> Observation {
        if distinct >= k as usize {
            Observation::Full
        } else if k >= 2 && distinct == (k - 1) as usize {
            Observation::Partial
        } else {
            Observation::Detected
        }
    }
}

impl Track {
    /// How many distinct sensors detected this target.
    pub fn distinct_sensors(&self) -> usize {
        let mut ids: Vec<usize> = self.detections.iter().map(|d| d.sensor).collect();
        ids.sort_unstable();
        ids.dedup();
        ids.len()
    }

    /// How well the team observes this target with k detections needed.
    pub fn observation(&self, k: u32) -> Observation {
        Observation::of(self.distinct_sensors(), k)
    }

    /// Fits the orthogonal-distance least-squares line. `None` when fewer than
    /// two detections or all at one point, which leaves the direction undefined.
    pub fn line(&self) -> Option<TrackLine> {
        let pts: Vec<DVec2> = self
            .detections
            .iter()
            .map(|d| d.position.as_dvec2())
            .collect();
        let (first, last) = (*pts.first()?, *pts.last()?);
        if pts.len() < 2 {
            return None;
        }
        let n = pts.len() as f64;
        let mean = pts.iter().copied().sum::<DVec2>() / n;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &pts {
            let d = *p - mean;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            syy += d.y * d.y;
        }
        if sxx + syy <= f64::EPSILON * (1.0 + mean.length_squared()) {
            return None;
        }
        // Principal axis of the 2×2 scatter matrix, in closed form.
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut direction = DVec2::new(angle.cos(), angle.sin());
        if (last - first).dot(direction) < 0.0 {
            direction = -direction;
        }
        let origin = mean + direction * (last - mean).dot(direction);
        let first_on_line = mean + direction * (first - mean).dot(direction);
        let (t0, t1) = (self.detections[0].t, self.detections[pts.len() - 1].t);
        let speed = if t1 > t0 {
            (origin - first_on_line).length() / (t1 - t0)
        } else {
            0.0
        };
        Some(TrackLine {
            origin,
            direction,
            speed,
            last_time: t1,
        })
    }
}

impl TrackLine {
    /// The frame's x axis: ŷ rotated by −90°.
    pub fn x_axis(&self) -> DVec2 {
        DVec2::new(self.direction.y, -self.direction.x)
    }

    /// Coordinates (x, y) of `p` in the track frame F.
    pub fn to_frame(&self, p: DVec2) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.x_axis()), d.dot(self.direction))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(t: f64, x: f32, y: f32, sensor: usize) -> Detection {
        Detection {
            t,
            position: Vec2::new(x, y),
            sensor,
        }
    }

    #[test]
    fn line_through_collinear_points_is_exact_and_oriented() {
        let track = Track {
            target: 1,
            detections: vec![
                det(0.0, 0.0, 10.0, 0),
                det(2.0, 0.0, 6.0, 1),
                det(4.0, 0.0, 2.0, 2),
            ],
        };
        let line = track.line().unwrap();
        assert!((line.direction - DVec2::new(0.0, -1.0)).length() < 1e-12);
        assert!((line.origin - DVec2::new(0.0, 2.0)).length() < 1e-9);
        assert!((line.speed - 2.0).abs() < 1e-9);
        // x̂ is ŷ turned clockwise: ŷ = (0,-1) → x̂ = (-1, 0).
        assert!((line.x_axis() - DVec2::new(-1.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn total_least_squares_is_orthogonal_not_vertical_offsets() {
        // Points on y = x with orthogonal offsets +e, −e, −e, +e, uncorrelated
        // with the position along the line: TLS recovers 45° exactly, while
        // regressing y on x would give a slope of 0.984.
        let track = Track {
            target: 1,
            detections: vec![
                det(0.0, 0.1, -0.1, 0),
                det(1.0, 0.9, 1.1, 1),
                det(2.0, 1.9, 2.1, 2),
                det(3.0, 3.1, 2.9, 3),
            ],
        };
        let line = track.line().unwrap();
        let expected = DVec2::new(1.0, 1.0).normalize();
        assert!(
            (line.direction - expected).length() < 1e-6,
            "{:?}",
            line.direction
        );
    }

    #[test]
    fn single_point_has_no_line() {
        let track = Track {
            target: 1,
            detections: vec![det(0.0, 1.0, 1.0, 0)],
        };
        assert!(track.line().is_none());
        assert_eq!(track.distinct_sensors(), 1);
        assert_eq!(track.observation(2), Observation::Partial);
        assert_eq!(track.observation(1), Observation::Full);
        assert_eq!(track.observation(3), Observation::Detected);
    }
}
