//! Simple polygons in the plane: the game area, obstacles and comm-poor zones.
//!
//! A [`Polygon`] is a validated, closed, simple polygon stored counter-clockwise.
//! Point tests and hulls go through parry2d; what parry does not offer (simplicity
//! and convexity checks, boundary distance) is small and lives here. This module
//! knows nothing about scenarios or sensors.

use glam::Vec2;
use parry2d::query::PointQuery;
use parry2d::shape::Segment;
use parry2d::transformation::convex_hull as convex_hull2;
use parry2d::utils::{point_in_poly2d, segments_intersection2d};

/// Why a vertex list is not an acceptable polygon.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// Two consecutive vertices coincide.
    #[error("vertices {0} and {1} coincide")]
    RepeatedVertex(usize, usize),
    /// Zero enclosed area (all vertices on a line).
    #[error("encloses no area (its vertices are collinear)")]
    ZeroArea,
    /// Two non-adjacent edges cross or touch.
    #[error("is self-intersecting: edge {0} meets edge {1}")]
    SelfIntersecting(usize, usize),
    /// A reflex vertex in a polygon that must be convex.
    #[error("is not convex: the turn at vertex {0} goes the wrong way")]
    NonConvex(usize),
}

/// A simple polygon, vertices counter-clockwise, no repeated closing vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Vec2>,
}

impl Polygon {
    /// Validates `vertices` (CW or CCW) as a simple polygon and stores it CCW.
    pub fn new(mut vertices: Vec<Vec2>) -> Result<Self, PolygonError> {
        if vertices.len() > 3 && vertices.first() == vertices.last() {
            vertices.pop(); // tolerate an explicitly closed ring
        }
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices(n));
        }
        for i in 0..n {
            let j = (i + 1) % n;
            if vertices[i] == vertices[j] {
                return Err(PolygonError::RepeatedVertex(i, j));
            }
        }
        let scale = bbox_extent(&vertices).max(f32::MIN_POSITIVE) as f64;
        let (v0, v1) = (vertices[0].as_dvec2(), vertices[1].as_dvec2());
        let collinear = vertices
            .iter()
            .all(|v| (v.as_dvec2() - v0).perp_dot(v1 - v0).abs() <= 1e-9 * scale * scale);
        if collinear {
            return Err(PolygonError::ZeroArea);
        }
        check_simple(&vertices)?;
        let area = signed_area(&vertices);
        if area.abs() <= 1e-9 * scale * scale {
            return Err(PolygonError::ZeroArea);
        }
        if area < 0.0 {
            vertices.reverse();
        }
        Ok(Polygon { vertices })
    }

    /// Like [`Polygon::new`], and also requires the polygon to be convex.
    pub fn new_convex(vertices: Vec<Vec2>) -> Result<Self, PolygonError> {
        let poly = Polygon::new(vertices)?;
        if let Some(v) = poly.reflex_vertex() {
            return Err(PolygonError::NonConvex(v));
        }
        Ok(poly)
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Vec2] {
        &self.vertices
    }

    /// Enclosed area (positive).
    pub fn area(&self) -> f64 {
        signed_area(&self.vertices)
    }

    /// Whether `p` lies inside (points exactly on the boundary may go either way).
    pub fn contains(&self, p: Vec2) -> bool {
        point_in_poly2d(p, &self.vertices)
    }

    /// Euclidean distance from `p` to the polygon's boundary.
    pub fn boundary_distance(&self, p: Vec2) -> f32 {
        self.edges()
            .map(|(a, b)| Segment::new(a, b).distance_to_local_point(p, true))
            .fold(f32::INFINITY, f32::min)
    }

    /// Edges as (start, end) pairs, the last one closing the ring.
    pub fn edges(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Axis-aligned bounding box as (min, max).
    pub fn bounds(&self) -> (Vec2, Vec2) {
        let min = self
            .vertices
            .iter()
            .copied()
            .fold(Vec2::INFINITY, Vec2::min);
        let max = self
            .vertices
            .iter()
            .copied()
            .fold(Vec2::NEG_INFINITY, Vec2::max);
        (min, max)
    }

    /// Vertices of the convex hull, counter-clockwise.
    pub fn convex_hull(&self) -> Vec<Vec2> {
        convex_hull2(&self.vertices)
    }

    /// The first vertex where a CCW walk turns clockwise, if any.
    fn reflex_vertex(&self) -> Option<usize> {
        let n = self.vertices.len();
        (0..n).find(|&i| {
            let prev = self.vertices[(i + n - 1) % n];
            let cur = self.vertices[i];
            let next = self.vertices[(i + 1) % n];
            (cur - prev).perp_dot(next - cur) < 0.0
        })
    }
}

/// Shoelace area, positive for counter-clockwise rings (accumulated in f64).
fn signed_area(v: &[Vec2]) -> f64 {
    let n = v.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (v[i].as_dvec2(), v[(i + 1) % n].as_dvec2());
            a.perp_dot(b)
        })
        .sum();
    twice / 2.0
}

fn bbox_extent(v: &[Vec2]) -> f32 {
    let min = v.iter().copied().fold(Vec2::INFINITY, Vec2::min);
    let max = v.iter().copied().fold(Vec2::NEG_INFINITY, Vec2::max);
    (max - min).max_element()
}

/// O(n²) check that no two non-adjacent edges meet; polygons here are small.
fn check_simple(v: &[Vec2]) -> Result<(), PolygonError> {
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        for j in (i + 1)..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (c, d) = (v[j], v[(j + 1) % n]);
            if adjacent {
                // Adjacent edges share a vertex; they must not fold back on each other.
                let (shared, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (u, w) = (p - shared, q - shared);
                if u.perp_dot(w).abs() <= 1e-7 * u.length() * w.length() && u.dot(w) > 0.0 {
                    return Err(PolygonError::SelfIntersecting(i, j));
                }
                continue;
            }
            if segments_intersection2d(a, b, c, d, 0.0).is_some() {
                return Err(PolygonError::SelfIntersecting(i, j));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(p: &[[f32; 2]]) -> Vec<Vec2> {
        p.iter().map(|&[x, y]| Vec2::new(x, y)).collect()
    }

    #[test]
    fn clockwise_input_is_stored_counter_clockwise() {
        let p = Polygon::new(v(&[[0., 0.], [0., 1.], [1., 1.], [1., 0.]])).unwrap();
        assert!(p.area() > 0.99 && p.area() < 1.01);
        assert!(p.contains(Vec2::new(0.5, 0.5)));
        assert!(!p.contains(Vec2::new(1.5, 0.5)));
    }

    #[test]
    fn bow_tie_is_self_intersecting() {
        let err = Polygon::new(v(&[[0., 0.], [1., 1.], [1., 0.], [0., 1.]])).unwrap_err();
        assert!(matches!(err, PolygonError::SelfIntersecting(_, _)), "{err}");
    }

    #[test]
    fn l_shape_is_simple_but_not_convex() {
        let l = v(&[[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]]);
        assert!(Polygon::new(l.clone()).is_ok());
        assert_eq!(
            Polygon::new_convex(l).unwrap_err(),
            PolygonError::NonConvex(3)
        );
    }

    #[test]
    fn degenerate_inputs_are_named() {
        assert_eq!(
            Polygon::new(v(&[[0., 0.], [1., 0.]])).unwrap_err(),
            PolygonError::TooFewVertices(2)
        );
        assert_eq!(
            Polygon::new(v(&[[0., 0.], [1., 0.], [2., 0.]])).unwrap_err(),
            PolygonError::ZeroArea
        );
        assert_eq!(
            Polygon::new(v(&[[0., 0.], [0., 0.], [1., 1.], [0., 1.]])).unwrap_err(),
            PolygonError::RepeatedVertex(0, 1)
        );
    }

    #[test]
    fn boundary_distance_of_square_centre() {
        let p = Polygon::new(v(&[[0., 0.], [4., 0.], [4., 4.], [0., 4.]])).unwrap();
        assert!((p.boundary_distance(Vec2::new(2., 2.)) - 2.0).abs() < 1e-6);
        assert!((p.boundary_distance(Vec2::new(5., 2.)) - 1.0).abs() < 1e-6);
    }
}
