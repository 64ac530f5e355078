//! Clipping what the picture draws to the area S, in world coordinates and
//! f64: C-target cones (convex) through a triangulation of S, so every
//! vertex drawn lies in S even where S is not convex (SVG's `clipPath` would
//! only hide the outside, and a single clipped polygon would bridge a notch
//! along the cone's edge), and polylines (trails, cone edges) cut where they
//! cross ∂S, keeping the pieces inside.

use crate::world::Polygon;
use glam::{DVec2, Vec2};

/// S as triangles (counter-clockwise), for clipping convex shapes to it.
pub(super) struct Area<'a> {
    polygon: &'a Polygon,
    /// `None` when ear clipping found no ear (only possible for a polygon
    /// that is not simple, which validation refuses).
    triangles: Option<Vec<[DVec2; 3]>>,
}

impl<'a> Area<'a> {
    pub(super) fn new(polygon: &'a Polygon) -> Area<'a> {
        let points: Vec<DVec2> = polygon.vertices().iter().map(|v| v.as_dvec2()).collect();
        Area {
            polygon,
            triangles: triangulate(&points),
        }
    }

    /// The convex polygon `shape` ∩ S as convex pieces (one per triangle of
    /// S it meets), counter-clockwise; empty if S could not be triangulated.
    pub(super) fn clip_convex(&self, shape: &[Vec2]) -> Vec<Vec<Vec2>> {
        let mut window: Vec<DVec2> = shape.iter().map(|v| v.as_dvec2()).collect();
        if signed_area(&window) < 0.0 {
            window.reverse();
        }
        let Some(triangles) = &self.triangles else {
            return Vec::new();
        };
        triangles
            .iter()
            .map(|t| clip_convex(t, &window))
            .filter(|piece| piece.len() >= 3 && signed_area(piece) > 1e-9)
            .map(|piece| piece.iter().map(|p| p.as_vec2()).collect())
            .collect()
    }

    /// The parts of the polyline `points` inside S (its closed boundary
    /// counted inside), each a polyline of at least two points.
    pub(super) fn clip_polyline(&self, points: &[Vec2]) -> Vec<Vec<Vec2>> {
        let edges: Vec<(DVec2, DVec2)> = self
            .polygon
            .edges()
            .map(|(a, b)| (a.as_dvec2(), b.as_dvec2()))
            .collect();
        let mut out: Vec<Vec<Vec2>> = Vec::new();
        let mut open = false;
        for w in points.windows(2) {
            let (p, q) = (w[0].as_dvec2(), w[1].as_dvec2());
            let mut cuts = vec![0.0, 1.0];
            cuts.extend(edges.iter().filter_map(|&(a, b)| crossing(p, q, a, b)));
            cuts.sort_by(f64::total_cmp);
            for c in cuts.windows(2) {
                let (s, e) = (p.lerp(q, c[0]), p.lerp(q, c[1]));
                if c[1] - c[0] < 1e-12 {
                    continue;
                }
                let inside = self.polygon.contains(s.lerp(e, 0.5).as_vec2());
                match (inside, open) {
                    (true, true) => out.last_mut().into_iter().for_each(|l| l.push(e.as_vec2())),
                    (true, false) => out.push(vec![s.as_vec2(), e.as_vec2()]),
                    (false, _) => {}
                }
                open = inside;
            }
        }
        out
    }
}

/// The signed area (positive counter-clockwise).
fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// Where, as a parameter in (0, 1) along p→q, the segment crosses a→b.
fn crossing(p: DVec2, q: DVec2, a: DVec2, b: DVec2) -> Option<f64> {
    let (r, s) = (q - p, b - a);
    let denom = r.perp_dot(s);
    if denom.abs() < 1e-12 * r.length() * s.length() {
        return None; // parallel: no single crossing point
    }
    let t = (a - p).perp_dot(s) / denom;
    let u = (a - p).perp_dot(r) / denom;
    ((0.0..=1.0).contains(&u) && t > 0.0 && t < 1.0).then_some(t)
}

/// Sutherland–Hodgman: the convex polygon `subject` clipped by the convex,
/// counter-clockwise `window`.
fn clip_convex(subject: &[DVec2], window: &[DVec2]) -> Vec<DVec2> {
    let mut out: Vec<DVec2> = subject.to_vec();
    for i in 0..window.len() {
        let (a, b) = (window[i], window[(i + 1) % window.len()]);
        let side = |p: DVec2| (b - a).perp_dot(p - a);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (p, q) = (input[j], input[(j + 1) % input.len()]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                out.push(p + (q - p) * (sp / (sp - sq)));
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

/// Ear clipping of a simple polygon into counter-clockwise triangles;
/// `None` if no ear is found (not a simple polygon). O(n³) at worst, for
/// areas of tens of vertices.
fn triangulate(points: &[DVec2]) -> Option<Vec<[DVec2; 3]>> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    if signed_area(points) < 0.0 {
        idx.reverse();
    }
    let scale = points
        .iter()
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()))
        .max(1.0);
    let flat = 1e-12 * scale * scale;
    let mut triangles = Vec::with_capacity(points.len());
    while idx.len() > 3 {
        let m = idx.len();
        let ear = (0..m).find_map(|i| {
            let (ia, ib, ic) = (idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]);
            let (a, b, c) = (points[ia], points[ib], points[ic]);
            let turn = (b - a).perp_dot(c - b);
            if turn.abs() <= flat {
                return Some((i, None)); // a straight vertex: drop it
            }
            let blocked = idx
                .iter()
                .any(|&j| j != ia && j != ib && j != ic && in_triangle(points[j], a, b, c));
            (turn > 0.0 && !blocked).then_some((i, Some([a, b, c])))
        })?;
        idx.remove(ear.0);
        triangles.extend(ear.1);
    }
    if idx.len() == 3 {
        let t = [points[idx[0]], points[idx[1]], points[idx[2]]];
        if signed_area(&t) > flat {
            triangles.push(t);
        }
    }
    Some(triangles)
}

/// Whether `p` lies in the counter-clockwise triangle abc or on its edges.
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    (b - a).perp_dot(p - a) >= 0.0
        && (c - b).perp_dot(p - b) >= 0.0
        && (a - c).perp_dot(p - c) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn notched() -> Polygon {
        // figure2's area: a notch cut out of the north edge.
        let v = [
            (0.0, 0.0),
            (200.0, 0.0),
            (200.0, 150.0),
            (120.0, 150.0),
            (110.0, 130.0),
            (90.0, 130.0),
            (80.0, 150.0),
            (0.0, 150.0),
        ];
        Polygon::new(v.iter().map(|&(x, y)| Vec2::new(x, y)).collect()).unwrap()
    }

    #[test]
    fn the_triangles_cover_the_area_exactly() {
        let s = notched();
        let area = Area::new(&s);
        let total: f64 = area
            .triangles
            .as_ref()
            .unwrap()
            .iter()
            .map(|t| signed_area(t))
            .sum();
        assert!((total - s.area()).abs() < 1e-6, "{total} vs {}", s.area());
    }

    #[test]
    fn a_cone_across_the_notch_keeps_to_the_area() {
        let s = notched();
        let area = Area::new(&s);
        let cone = [
            Vec2::new(99.0, 100.0),
            Vec2::new(101.0, 100.0),
            Vec2::new(160.0, 400.0),
            Vec2::new(40.0, 400.0),
        ];
        let pieces = area.clip_convex(&cone);
        assert!(!pieces.is_empty());
        let covered: f64 = pieces
            .iter()
            .map(|p| signed_area(&p.iter().map(|v| v.as_dvec2()).collect::<Vec<_>>()))
            .sum();
        assert!(covered > 100.0);
        for p in pieces.iter().flatten() {
            assert!(s.contains(*p) || s.boundary_distance(*p) < 1e-3, "{p}");
        }
    }

    #[test]
    fn a_polyline_leaving_the_area_is_cut_at_the_boundary() {
        let s = notched();
        let area = Area::new(&s);
        let line = [
            Vec2::new(50.0, 140.0),
            Vec2::new(100.0, 140.0),
            Vec2::new(150.0, 140.0),
            Vec2::new(150.0, 170.0),
        ];
        let parts = area.clip_polyline(&line);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert!((parts[0].last().unwrap().x - 85.0).abs() < 1e-3);
        assert!((parts[1][0].x - 115.0).abs() < 1e-3);
        assert!((parts[1].last().unwrap().y - 150.0).abs() < 1e-3);
    }
}
