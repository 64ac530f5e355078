//! Where targets may enter S: the stretches of ∂S whose point, moved inward
//! by a small offset δ, lies inside S and outside every obstacle (SPEC §2:
//! targets enter at a boundary point, heading into S).
//!
//! Computed once per scenario, exactly: for each edge of S the segment offset
//! inward by δ is cut at its crossings with the edges of S and of the
//! obstacles, and each piece is kept or dropped by the state of its
//! midpoint. A piece has no crossing inside it, so its midpoint speaks for
//! all of it. The midpoint is inside S when the short segment from its edge
//! to it crosses no other edge of S (it starts on S's boundary heading
//! inward). Edges of S are found through a uniform grid of buckets over S's
//! bounding box (about one edge per bucket), so a boundary of n edges costs
//! about O(n) rather than O(n²); obstacles are few and tested whole, behind
//! a bounding-box test.
//! Entry points are then drawn uniformly by length over what was kept, with a
//! single random number and no rejection loop.
//!
//! **The offset rule.** δ = 1/4000 of the diagonal of S's bounding box
//! (0.053 m for a 150 m square, 0.0625 m for a 200 m × 150 m area), but never
//! below 8 f32 ulps of S's largest coordinate, so the offset survives f32
//! rounding far from the origin. An area thinner than δ, or an obstacle that
//! covers the whole boundary, leaves no stretch: validation refuses such a
//! scenario when it has targets.

use super::polygon::Polygon;
use glam::{DVec2, Vec2};

/// The offset δ as a share of the diagonal of S's bounding box.
pub const ENTRY_OFFSET_SHARE: f64 = 1.0 / 4000.0;

/// One stretch of an edge of S where targets may enter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntryStretch {
    /// Index of the edge of S (edge i runs from vertex i to vertex i + 1).
    pub edge: usize,
    /// Where the stretch starts, on the edge.
    pub start: DVec2,
    /// Where it ends, on the edge.
    pub end: DVec2,
    /// The edge's unit inward normal: a target entering here heads this way.
    pub inward: DVec2,
}

impl EntryStretch {
    /// Length, m.
    pub fn length(&self) -> f64 {
        self.start.distance(self.end)
    }
}

/// Every stretch of ∂S where a target may enter, with the offset δ.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EntryStretches {
    offset: f64,
    stretches: Vec<EntryStretch>,
    /// Running length at the end of each stretch.
    cumulative: Vec<f64>,
}

impl EntryStretches {
    /// The stretches of `area`'s boundary outside `obstacles`, offset by the
    /// rule of the module docs.
    pub fn compute(area: &Polygon, obstacles: &[Polygon]) -> EntryStretches {
        let offset = entry_offset(area);
        EntryStretches::with_offset(area, obstacles, offset)
    }

    /// Like [`EntryStretches::compute`] with a given offset δ > 0.
    pub fn with_offset(area: &Polygon, obstacles: &[Polygon], offset: f64) -> EntryStretches {
        let cutter = Cutter {
            index: EdgeIndex::new(area),
            obstacles,
            boxes: obstacles.iter().map(dbounds).collect(),
        };
        let mut candidates = Vec::new();
        let mut stretches = Vec::new();
        for (edge, (a, b)) in area.edges().enumerate() {
            let (a, b) = (a.as_dvec2(), b.as_dvec2());
            cutter.edge_stretches(edge, (a, b), offset, &mut candidates, &mut stretches);
        }
        stretches.retain(|s| s.length() > 0.0);
        let mut total = 0.0;
        let cumulative = stretches
            .iter()
            .map(|s| {
                total += s.length();
                total
            })
            .collect();
        EntryStretches {
            offset,
            stretches,
            cumulative,
        }
    }

    /// The offset δ, m.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The stretches, by edge of S.
    pub fn stretches(&self) -> &[EntryStretch] {
        &self.stretches
    }

    /// Whether no target can enter anywhere.
    pub fn is_empty(&self) -> bool {
        self.stretches.is_empty()
    }

    /// Total length of the stretches, m.
    pub fn total_length(&self) -> f64 {
        self.cumulative.last().copied().unwrap_or(0.0)
    }

    /// The entry point `s` metres along the stretches (clamped to
    /// [0, total]), already δ inside S, and its unit inward heading; `None`
    /// when there is no stretch. With `s` uniform on [0, total) the point is
    /// uniform by length over the stretches.
    pub fn point_at(&self, s: f64) -> Option<(Vec2, Vec2)> {
        let last = self.stretches.len().checked_sub(1)?;
        let s = s.clamp(0.0, self.total_length());
        let i = self.cumulative.partition_point(|&c| c <= s).min(last);
        let st = &self.stretches[i];
        let before = if i == 0 { 0.0 } else { self.cumulative[i - 1] };
        let share = ((s - before) / st.length()).clamp(0.0, 1.0);
        let p = st.start + (st.end - st.start) * share + st.inward * self.offset;
        Some((p.as_vec2(), st.inward.as_vec2()))
    }
}

/// δ for `area` (the module docs' rule).
pub fn entry_offset(area: &Polygon) -> f64 {
    let (lo, hi) = dbounds(area);
    let diagonal = lo.distance(hi);
    let magnitude = lo.abs().max(hi.abs()).max_element();
    (diagonal * ENTRY_OFFSET_SHARE).max(8.0 * f32::EPSILON as f64 * magnitude)
}

fn dbounds(p: &Polygon) -> (DVec2, DVec2) {
    let (lo, hi) = p.bounds();
    (lo.as_dvec2(), hi.as_dvec2())
}

fn stretch(edge: usize, a: DVec2, b: DVec2, inward: DVec2, t0: f64, t1: f64) -> EntryStretch {
    EntryStretch {
        edge,
        start: a + (b - a) * t0,
        end: a + (b - a) * t1,
        inward,
    }
}

/// Whether segment q→p meets segment (c, d) anywhere past q (touching counts).
fn crossing_closed(q: DVec2, p: DVec2, (c, d): (DVec2, DVec2)) -> bool {
    let (r, s) = (p - q, d - c);
    let denom = r.perp_dot(s);
    if denom.abs() <= 1e-12 * r.length() * s.length() {
        return false;
    }
    let w = c - q;
    let (t, u) = (w.perp_dot(s) / denom, w.perp_dot(r) / denom);
    let tol = 1e-12;
    t > tol && t <= 1.0 + tol && (-tol..=1.0 + tol).contains(&u)
}

/// What cuts an edge of S offset inward: the other edges of S (through
/// their index) and the obstacles' edges (behind their bounding boxes).
struct Cutter<'a> {
    index: EdgeIndex,
    obstacles: &'a [Polygon],
    /// Each obstacle's bounding box.
    boxes: Vec<(DVec2, DVec2)>,
}

impl Cutter<'_> {
    /// Appends to `stretches` the pieces of edge `edge`, running `a` → `b`,
    /// whose points offset inward by `offset` are free. `candidates` is
    /// scratch space, reused across edges.
    fn edge_stretches(
        &self,
        edge: usize,
        (a, b): (DVec2, DVec2),
        offset: f64,
        candidates: &mut Vec<usize>,
        stretches: &mut Vec<EntryStretch>,
    ) {
        let dir = (b - a).normalize_or_zero();
        if dir == DVec2::ZERO {
            return;
        }
        // Vertices are counter-clockwise: the inward normal is dir turned left.
        let inward = dir.perp();
        let (p0, p1) = (a + inward * offset, b + inward * offset);
        let cuts = self.cuts(p0, p1, candidates);
        let mut near = Vec::new();
        let mut open: Option<f64> = None;
        for w in cuts.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            let t = 0.5 * (t0 + t1);
            let (q, p) = (a + (b - a) * t, p0 + (p1 - p0) * t);
            if self.is_free(edge, q, p, &mut near) {
                open.get_or_insert(t0);
            } else if let Some(s) = open.take() {
                stretches.push(stretch(edge, a, b, inward, s, t0));
            }
        }
        if let Some(s) = open {
            stretches.push(stretch(edge, a, b, inward, s, 1.0));
        }
    }

    /// Where the offset edge `p0` → `p1` crosses an edge of S or of an
    /// obstacle, as parameters t in [0, 1], with 0 and 1, sorted, no repeats.
    fn cuts(&self, p0: DVec2, p1: DVec2, candidates: &mut Vec<usize>) -> Vec<f64> {
        let (lo, hi) = (p0.min(p1), p0.max(p1));
        let mut cuts = vec![0.0, 1.0];
        self.index.near(lo, hi, candidates);
        for &e in candidates.iter() {
            let (c, d) = self.index.edges[e];
            if let Some(t) = crossing(p0, p1, c, d) {
                cuts.push(t);
            }
        }
        for (o, &(olo, ohi)) in self.obstacles.iter().zip(&self.boxes) {
            if !(ohi.cmpge(lo).all() && olo.cmple(hi).all()) {
                continue;
            }
            for (c, d) in o.edges() {
                let (c, d) = (c.as_dvec2(), d.as_dvec2());
                if c.max(d).cmplt(lo).any() || c.min(d).cmpgt(hi).any() {
                    continue;
                }
                if let Some(t) = crossing(p0, p1, c, d) {
                    cuts.push(t);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts
    }

    /// Whether `p`, the point of edge `edge`'s point `q` offset inward, is
    /// inside S (the segment q → p crosses no other edge of S) and outside
    /// every obstacle. `near` is scratch space.
    fn is_free(&self, edge: usize, q: DVec2, p: DVec2, near: &mut Vec<usize>) -> bool {
        self.index.near(q.min(p), q.max(p), near);
        let leaves_s = near
            .iter()
            .any(|&e| e != edge && crossing_closed(q, p, self.index.edges[e]));
        let p = p.as_vec2();
        !leaves_s && !self.obstacles.iter().any(|o| o.contains(p))
    }
}

/// The edges of S in a uniform grid of buckets over its bounding box, each
/// edge in every bucket its bounding box overlaps.
struct EdgeIndex {
    edges: Vec<(DVec2, DVec2)>,
    lo: DVec2,
    cell: f64,
    nx: usize,
    ny: usize,
    buckets: Vec<Vec<u32>>,
}

impl EdgeIndex {
    fn new(area: &Polygon) -> EdgeIndex {
        let edges: Vec<(DVec2, DVec2)> = area
            .edges()
            .map(|(a, b)| (a.as_dvec2(), b.as_dvec2()))
            .collect();
        let (lo, hi) = dbounds(area);
        let extent = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
        // About as many buckets as edges, square-ish.
        let side = (edges.len() as f64).sqrt().ceil().max(1.0);
        let cell = extent.max_element() / side;
        let nx = ((extent.x / cell).ceil() as usize).clamp(1, 4096);
        let ny = ((extent.y / cell).ceil() as usize).clamp(1, 4096);
        let mut index = EdgeIndex {
            edges,
            lo,
            cell,
            nx,
            ny,
            buckets: vec![Vec::new(); nx * ny],
        };
        for (e, &(a, b)) in index.edges.iter().enumerate() {
            let ((x0, y0), (x1, y1)) = (index.bucket(a.min(b)), index.bucket(a.max(b)));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    index.buckets[y * nx + x].push(e as u32);
                }
            }
        }
        index
    }

    fn bucket(&self, p: DVec2) -> (usize, usize) {
        let f = (p - self.lo) / self.cell;
        let clamp = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        (clamp(f.x, self.nx), clamp(f.y, self.ny))
    }

    /// The edges whose buckets overlap the box [lo, hi], sorted, once each.
    fn near(&self, lo: DVec2, hi: DVec2, out: &mut Vec<usize>) {
        out.clear();
        let ((x0, y0), (x1, y1)) = (self.bucket(lo), self.bucket(hi));
        for y in y0..=y1 {
            for x in x0..=x1 {
                out.extend(self.buckets[y * self.nx + x].iter().map(|&e| e as usize));
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}

/// The parameter t ∈ (0, 1) where segment p0→p1 crosses segment c→d, if it
/// does (parallel segments: none; their overlap is settled by midpoints).
fn crossing(p0: DVec2, p1: DVec2, c: DVec2, d: DVec2) -> Option<f64> {
    let (r, s) = (p1 - p0, d - c);
    let denom = r.perp_dot(s);
    if denom.abs() <= 1e-12 * r.length() * s.length() {
        return None;
    }
    let q = c - p0;
    let t = q.perp_dot(s) / denom;
    let u = q.perp_dot(r) / denom;
    let tol = 1e-12;
    (t > 0.0 && t < 1.0 && u >= -tol && u <= 1.0 + tol).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(p: &[[f32; 2]]) -> Polygon {
        Polygon::new(p.iter().map(|&[x, y]| Vec2::new(x, y)).collect()).unwrap()
    }

    fn square(x0: f32, y0: f32, x1: f32, y1: f32) -> Polygon {
        poly(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    }

    #[test]
    fn a_free_square_enters_along_its_whole_perimeter() {
        let s = EntryStretches::compute(&square(0.0, 0.0, 150.0, 150.0), &[]);
        assert_eq!(s.stretches().len(), 4);
        assert!((s.total_length() - 600.0).abs() < 1e-9);
        assert!((s.offset() - 150.0 * 2f64.sqrt() / 4000.0).abs() < 1e-12);
        assert!((s.offset() - 0.05).abs() < 0.01);
    }

    #[test]
    fn an_obstacle_on_the_boundary_cuts_its_stretch_out() {
        let area = square(0.0, 0.0, 100.0, 100.0);
        // Touches the south edge over x ∈ [40, 60].
        let o = square(40.0, 0.0, 60.0, 10.0);
        let s = EntryStretches::compute(&area, std::slice::from_ref(&o));
        assert!(
            (s.total_length() - 380.0).abs() < 1e-3,
            "{}",
            s.total_length()
        );
        let south: Vec<_> = s.stretches().iter().filter(|x| x.edge == 0).collect();
        assert_eq!(south.len(), 2);
        assert!((south[0].end.x - 40.0).abs() < 1e-9 && (south[1].start.x - 60.0).abs() < 1e-9);
        for i in 0..=1000 {
            let (p, n) = s.point_at(s.total_length() * i as f64 / 1000.0).unwrap();
            assert!(area.contains(p) && !o.contains(p), "{p}");
            assert!((n.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn a_dense_boundary_takes_linear_time_and_enters_all_around() {
        // 100,000 vertices: quadratic work would take minutes here.
        let n = 100_000;
        let ring: Vec<Vec2> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                Vec2::new((90.0 * a.cos()) as f32, (90.0 * a.sin()) as f32)
            })
            .collect();
        let area = Polygon::new(ring).unwrap();
        let started = std::time::Instant::now();
        let s = EntryStretches::compute(&area, &[]);
        eprintln!("100,000-vertex boundary: {:?}", started.elapsed());
        let perimeter: f64 = area.edges().map(|(a, b)| a.distance(b) as f64).sum();
        assert!((s.total_length() - perimeter).abs() < 1e-3 * perimeter);
        for i in 0..200 {
            let (p, _) = s.point_at(s.total_length() * i as f64 / 200.0).unwrap();
            assert!(area.contains(p), "{p}");
        }
    }

    #[test]
    fn a_notch_keeps_only_what_lies_inside() {
        // A square with a deep, narrow notch (2 m wide) from the north edge:
        // points offset from the notch walls stay inside, and every drawn
        // point is in S.
        let area = poly(&[
            [0.0, 0.0],
            [100.0, 0.0],
            [100.0, 100.0],
            [51.0, 100.0],
            [51.0, 10.0],
            [49.0, 10.0],
            [49.0, 100.0],
            [0.0, 100.0],
        ]);
        let s = EntryStretches::compute(&area, &[]);
        let perimeter: f64 = area.edges().map(|(a, b)| a.distance(b) as f64).sum();
        assert!(s.total_length() > perimeter - 1.0 && s.total_length() <= perimeter);
        for i in 0..=4000 {
            let (p, _) = s.point_at(s.total_length() * i as f64 / 4000.0).unwrap();
            assert!(area.contains(p), "{p}");
        }
    }

    #[test]
    fn an_obstacle_equal_to_the_area_leaves_no_stretch() {
        let area = square(0.0, 0.0, 100.0, 100.0);
        let s = EntryStretches::compute(&area, std::slice::from_ref(&area));
        assert!(s.is_empty());
        assert_eq!(s.total_length(), 0.0);
        assert!(s.point_at(0.0).is_none());
    }

    #[test]
    fn an_area_thinner_than_the_offset_leaves_no_stretch() {
        // A 1 cm sliver: every edge's offset by δ = 0.025 m leaves it.
        let s = EntryStretches::compute(&poly(&[[0.0, 0.0], [100.0, 0.0], [50.0, 0.01]]), &[]);
        assert!(s.offset() > 0.01);
        assert!(s.is_empty(), "{:?}", s.stretches());
        // A strip as thin is entered by its short ends, along it.
        let s = EntryStretches::compute(&square(0.0, 0.0, 100.0, 0.01), &[]);
        let ends: Vec<_> = s.stretches().iter().map(|x| (x.edge, x.inward)).collect();
        assert_eq!(ends, [(1, DVec2::NEG_X), (3, DVec2::X)]);
    }

    #[test]
    fn an_acute_corner_loses_the_bit_whose_offset_leaves_the_area() {
        // A thin triangle: near its sharp tip the inward offset of one edge
        // lies outside the other.
        let area = poly(&[[0.0, 0.0], [100.0, 0.0], [100.0, 1.0]]);
        let s = EntryStretches::compute(&area, &[]);
        assert!(!s.is_empty());
        let perimeter: f64 = area.edges().map(|(a, b)| a.distance(b) as f64).sum();
        assert!(s.total_length() < perimeter);
        for i in 0..=2000 {
            let (p, _) = s.point_at(s.total_length() * i as f64 / 2000.0).unwrap();
            assert!(area.contains(p), "{p}");
        }
    }
}
