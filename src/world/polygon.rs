//! Simple polygons in the plane: the game area, obstacles and comm-poor zones.
//!
//! A [`Polygon`] is a validated, closed, simple polygon stored counter-clockwise.
//! Point tests and hulls go through parry2d; what parry does not offer (simplicity
//! and convexity checks, boundary distance) is small and lives here. This module
//! knows nothing about scenarios or sensors.
//!
//! Simplicity is decided exactly for the stored `f32` coordinates, with exact
//! orientation predicates and a Shamos–Hoey sweep in O(n log n) (submodule
//! `simple`, in `simple.rs`), so large, dense or nearly collinear boundaries
//! (a 100,000-vertex circle, a zig-zag of sub-millimetre amplitude) are
//! neither refused by rounding nor slow to check.

use glam::Vec2;
use parry2d::query::PointQuery;
use parry2d::shape::Segment;
use parry2d::transformation::convex_hull as convex_hull2;
use parry2d::utils::point_in_poly2d;

#[path = "simple.rs"]
mod simple;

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
    ///
    /// A closing vertex equal to the first is dropped. The checks, in order:
    /// at least 3 vertices; no two consecutive vertices equal; not all vertices
    /// on one line (within a tolerance relative to the bounding box); no two
    /// edges meet ([`PolygonError::SelfIntersecting`] names a pair `(i, j)`,
    /// `i < j`, edge `i` running from vertex `i` to vertex `i + 1`); a non-zero
    /// area (same tolerance). The simplicity check is exact for the `f32`
    /// coordinates: non-adjacent edges must not share any point (crossing,
    /// touching, collinear overlap, a repeated vertex), and adjacent edges must
    /// not fold back onto each other. It takes O(n log n) time and O(n) memory
    /// on every input.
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
        if let Some((i, j)) = simple::meeting_edges(&vertices) {
            return Err(PolygonError::SelfIntersecting(i, j));
        }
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

#[cfg(test)]
mod tests {
    use super::simple::tests::{brute_force, pair_meets};
    use super::*;
    use std::time::Instant;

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

    /// `n` points on a circle of radius 90, computed in f64 and stored as f32.
    fn circle(n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                Vec2::new((90.0 * t.cos()) as f32, (90.0 * t.sin()) as f32)
            })
            .collect()
    }

    /// `Polygon::new`, timed on stderr (`--nocapture` shows it).
    fn timed_new(what: &str, v: &[Vec2]) -> Result<Polygon, PolygonError> {
        let start = Instant::now();
        let result = Polygon::new(v.to_vec());
        eprintln!("{what} ({} vertices): {:?}", v.len(), start.elapsed());
        result
    }

    /// Asserts that `v` is refused as self-intersecting with a pair of edges
    /// that really meet (exactly), and, for small rings, that the brute force
    /// agrees; returns the pair.
    fn refused(what: &str, v: &[Vec2]) -> (usize, usize) {
        match timed_new(what, v) {
            Err(PolygonError::SelfIntersecting(i, j)) => {
                assert!(
                    pair_meets(v, (i, j)),
                    "{what}: edges {i} and {j} do not meet"
                );
                if v.len() <= 2_000 {
                    assert!(brute_force(v).is_some(), "{what}");
                }
                (i, j)
            }
            Err(other) => panic!("{what}: expected SelfIntersecting, got {other}"),
            Ok(_) => panic!("{what}: expected SelfIntersecting, accepted"),
        }
    }

    /// Asserts that `v` is accepted (and, for small rings, that the brute force
    /// finds no meeting pair).
    fn accepted(what: &str, v: &[Vec2]) {
        if let Err(err) = timed_new(what, v) {
            panic!("{what}: refused: {err}");
        }
        if v.len() <= 2_000 {
            assert_eq!(brute_force(v), None, "{what}");
        }
    }

    /// Bottom: `m` vertices from x = 0 to 100 alternating between y = 0 and
    /// y = 1e-4; top: a rectangle 10 m high. `m + 2` vertices.
    fn zigzag(m: usize) -> Vec<Vec2> {
        let mut v: Vec<Vec2> = (0..m)
            .map(|i| {
                let x = 100.0 * i as f64 / (m - 1) as f64;
                Vec2::new(x as f32, if i % 2 == 1 { 1e-4 } else { 0.0 })
            })
            .collect();
        v.extend([Vec2::new(100.0, 10.0), Vec2::new(0.0, 10.0)]);
        v
    }

    /// `f32` `ulps` steps above `x` (positive `x`).
    fn ulps_above(x: f32, ulps: u32) -> f32 {
        f32::from_bits(x.to_bits() + ulps)
    }

    /// A saw-tooth of `teeth` ramps, each 4 ulps wide (x from 1.0) and 3 ulps
    /// high (y from 50.0), with vertical drops, under a rectangle top at y = 51.
    /// `2 teeth + 2` vertices: vertex `2i - 1` is the tip `(x_i, b + h)`,
    /// vertex `2i` the foot `(x_i, b)`.
    fn sawtooth(teeth: u32) -> Vec<Vec2> {
        let x = |i: u32| ulps_above(1.0, 4 * i);
        let (b, tip) = (50.0, ulps_above(50.0, 3));
        let mut v = vec![Vec2::new(x(0), b)];
        for i in 1..=teeth {
            v.push(Vec2::new(x(i), tip));
            if i < teeth {
                v.push(Vec2::new(x(i), b));
            }
        }
        v.extend([Vec2::new(x(teeth), 51.0), Vec2::new(x(0), 51.0)]);
        v
    }

    /// A square wave of `periods` periods, each 2 mm long and 1e-4 m high,
    /// under a rectangle top: many disjoint collinear edges on two lines.
    /// `4 periods + 2` vertices; period `j` is `(x_2j, 0), (x_2j+1, 0),
    /// (x_2j+1, h), (x_2j+2, h)`.
    fn crenellation(periods: usize) -> Vec<Vec2> {
        let x = |i: usize| (i as f64 * 1e-3) as f32;
        let h = 1e-4;
        let mut v = Vec::with_capacity(4 * periods + 2);
        for j in 0..periods {
            v.extend([
                Vec2::new(x(2 * j), 0.0),
                Vec2::new(x(2 * j + 1), 0.0),
                Vec2::new(x(2 * j + 1), h),
                Vec2::new(x(2 * j + 2), h),
            ]);
        }
        v.extend([Vec2::new(x(2 * periods), 1.0), Vec2::new(0.0, 1.0)]);
        v
    }

    /// A comb of `teeth` horizontal teeth 99 m long off a 1 m spine: about
    /// half the edges are on the sweep line at once. `4 teeth` vertices.
    fn comb(teeth: usize) -> Vec<Vec2> {
        let mut v = vec![Vec2::new(0.0, 0.0)];
        for i in 0..teeth {
            let y = 2.0 * i as f32;
            v.extend([Vec2::new(100.0, y), Vec2::new(100.0, y + 1.0)]);
            if i + 1 < teeth {
                v.extend([Vec2::new(1.0, y + 1.0), Vec2::new(1.0, y + 2.0)]);
            }
        }
        v.push(Vec2::new(0.0, 2.0 * teeth as f32 - 1.0));
        v
    }

    #[test]
    fn large_circles_are_simple() {
        for n in [20_000, 100_000] {
            let p = timed_new("circle", &circle(n)).unwrap();
            let expected = std::f64::consts::PI * 90.0 * 90.0;
            assert!((p.area() - expected).abs() / expected < 1e-4);
        }
    }

    #[test]
    fn circle_with_a_vertex_moved_across_is_refused() {
        let mut v = circle(100_000);
        v[50_000] = Vec2::new(91.0, 0.0); // from (-90, 0) across the edges at vertex 0
        refused("circle, one vertex across", &v);
        let mut v = circle(1_000);
        v[10] = v[500].lerp(v[501], 0.5); // onto the far side of the circle
        refused("small circle, vertex near an edge", &v);
        let mut v = circle(1_000);
        v[10] = v[500];
        assert_eq!(refused("small circle, repeated vertex", &v), (10, 500));
    }

    #[test]
    fn dense_near_collinear_outlines_are_simple() {
        accepted("zig-zag 1e-4 m", &zigzag(99_998));
        accepted("saw-tooth of 3-ulp teeth", &sawtooth(49_999));
        accepted("crenellation", &crenellation(24_999));
        accepted("comb", &comb(25_000));
        accepted("small zig-zag", &zigzag(300));
        accepted("small saw-tooth", &sawtooth(300));
        accepted("small crenellation", &crenellation(100));
        accepted("small comb", &comb(100));
    }

    #[test]
    fn zigzag_with_a_vertex_moved_is_refused() {
        for m in [99_998, 300] {
            let base = zigzag(m);
            // A tip (odd index) half-way along.
            let k = (m / 2) | 1;
            // Crossing: the tip pulled three steps to the right.
            let mut v = base.clone();
            v[k].x = base[k + 3].x;
            refused("zig-zag, crossing", &v);
            // Touching: the tip pulled up onto the top edge (edge m).
            let mut v = base.clone();
            v[k].y = 10.0;
            let (i, j) = refused("zig-zag, touching the top", &v);
            assert!(j == m && (i == k - 1 || i == k), "{i} {j}");
        }
    }

    #[test]
    fn sawtooth_with_a_vertex_moved_is_refused() {
        for teeth in [49_999, 300] {
            let base = sawtooth(teeth);
            let tip = 2 * (teeth as usize / 2) - 1;
            // Crossing: a tip moved three teeth to the right, at its height.
            let mut v = base.clone();
            v[tip].x = base[tip + 6].x;
            refused("saw-tooth, crossing", &v);
            // Touching: a tip raised onto the top edge.
            let mut v = base.clone();
            v[tip].y = 51.0;
            let (_, j) = refused("saw-tooth, touching the top", &v);
            assert_eq!(j, base.len() - 2);
            // A foot moved onto the next foot: a repeated vertex.
            let mut v = base.clone();
            v[tip + 1] = base[tip + 3];
            refused("saw-tooth, repeated vertex", &v);
        }
    }

    #[test]
    fn crenellation_with_a_vertex_moved_is_refused() {
        for periods in [24_999, 100] {
            let base = crenellation(periods);
            let j = periods / 2;
            // Collinear overlap: the top of a rise moved down onto the middle
            // of the next bottom edge, so edge 4j+1 runs along edge 4j+4.
            let mut v = base.clone();
            let (a, b) = (base[4 * j + 4].x, base[4 * j + 5].x);
            v[4 * j + 2] = Vec2::new(((f64::from(a) + f64::from(b)) / 2.0) as f32, 0.0);
            assert!(pair_meets(&v, (4 * j + 1, 4 * j + 4)));
            refused("crenellation, collinear overlap", &v);
            // Touching: the top of a rise raised onto the top edge.
            let mut v = base.clone();
            v[4 * j + 2].y = 1.0;
            let (i, k) = refused("crenellation, touching the top", &v);
            assert!(k == base.len() - 2 && (i == 4 * j + 1 || i == 4 * j + 2));
        }
    }

    #[test]
    fn comb_with_a_vertex_moved_is_refused() {
        for teeth in [25_000, 100] {
            let mut v = comb(teeth);
            let k = 1 + 4 * (teeth / 2) + 1; // the (100, 2i + 1) corner of tooth i
            assert_eq!(v[k].x, 100.0);
            v[k].y += 1.5; // past the next tooth's lower edge end
            refused("comb, tooth corner moved up", &v);
        }
    }

    #[test]
    fn adjacent_edges_folding_back_are_refused() {
        // Edge 0 runs up the closing edge (edge 3): an adjacent overlap.
        let v = v(&[[0., 0.], [0., 0.5], [1., 1.], [0., 1.]]);
        assert_eq!(
            Polygon::new(v).unwrap_err(),
            PolygonError::SelfIntersecting(0, 3)
        );
        let mut z = zigzag(300);
        z[1] = Vec2::new(0.0, 5.0); // up the left side
        assert_eq!(refused("zig-zag, fold-back", &z), (0, 301));
    }
}
