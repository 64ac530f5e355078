//! Exact simplicity test for a closed polygonal ring (a submodule of `polygon`).
//!
//! [`meeting_edges`] decides whether any two edges of a ring meet where they
//! should not, and names such a pair. Edge `i` runs from vertex `i` to vertex
//! `i + 1` (the last one closes the ring).
//!
//! # What is exact
//! The vertices are converted from `f32` to `f64`, which is exact, and every
//! decision is taken with Shewchuk's adaptive orientation predicate
//! ([`robust::orient2d`], whose sign is exact: differences and products of `f32`
//! values can neither overflow nor underflow in `f64`) or with plain coordinate
//! comparisons. The answer is therefore exact for the stored `f32` coordinates:
//! no tolerance, no rounding, whatever the size, spacing or curvature of the ring.
//! Touching counts as meeting: two non-adjacent edges meet if their closed
//! segments share a point (crossing, a vertex on another edge, a repeated vertex,
//! collinear overlap). Two adjacent edges share their common vertex; they meet
//! only if they fold back onto each other (collinear, pointing the same way from
//! the shared vertex).
//!
//! # Complexity
//! O(n log n) time and O(n) memory on every input: an O(n) pass for fold-backs,
//! a sort that finds repeated vertices, and a Shamos–Hoey sweep over the vertices
//! in lexicographic (x, then y) order that keeps the edges crossing the sweep
//! line in a `BTreeSet` ordered by height, and tests each pair of edges that
//! become neighbours there (O(log n) per event). The sweep only answers whether
//! some pair meets; it is not the leftmost pair nor all of them.
//!
//! # Why the sweep finds a pair if there is one
//! After the two first passes, edges share endpoints only when they are
//! adjacent, and adjacent edges never meet. Ordering points lexicographically is
//! sweeping with a line turned infinitesimally off the vertical, so no edge is
//! parallel to it (a vertical edge runs "upwards" along the sweep). The order of
//! two edges along the sweep line is decided at the later left endpoint of the
//! two, from the sign of `orient2d`; for edges that do not meet it is the same at
//! every position they share, so the set stays consistent until the sweep
//! reaches the lexicographically smallest meeting point `P`. If `P` is interior
//! to both edges of a meeting pair, or if a vertex ending there lies on another
//! edge, then just before `P` the edges through `P` are consecutive in the set,
//! so a meeting pair was neighbours at some time and was tested then. Otherwise
//! `P` is a vertex where both of its edges start, lying inside one other edge;
//! every other edge is strictly above or below `P`, so each new edge lands next
//! to the one through `P` and is tested against it.

use std::cmp::Ordering;
use std::collections::BTreeSet;
use std::ops::Bound::{Excluded, Unbounded};

use glam::Vec2;
use robust::{orient2d, Coord};

/// A vertex in f64 (exact copy of the f32 one, with -0.0 turned into +0.0 so that
/// `total_cmp` orders equal points together).
type Pt = [f64; 2];

fn to_pt(v: Vec2) -> Pt {
    [f64::from(v.x) + 0.0, f64::from(v.y) + 0.0]
}

/// Exact orientation: positive if `c` lies left of the directed line `a → b`,
/// negative if right, zero if the three points are collinear.
fn orient(a: Pt, b: Pt, c: Pt) -> f64 {
    let coord = |p: Pt| Coord { x: p[0], y: p[1] };
    orient2d(coord(a), coord(b), coord(c))
}

/// Lexicographic (x, then y) order: the order of the sweep.
fn lex(a: Pt, b: Pt) -> Ordering {
    a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1]))
}

/// Whether `p`, known to be collinear with `a` and `b`, lies on the closed
/// segment `ab` (exact: comparisons only).
fn on_collinear_segment(a: Pt, b: Pt, p: Pt) -> bool {
    a[0].min(b[0]) <= p[0]
        && p[0] <= a[0].max(b[0])
        && a[1].min(b[1]) <= p[1]
        && p[1] <= a[1].max(b[1])
}

/// Whether the closed segments `ab` and `cd` share a point (exact).
pub(super) fn segments_meet(a: Pt, b: Pt, c: Pt, d: Pt) -> bool {
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    let opposite = |p: f64, q: f64| (p > 0.0 && q < 0.0) || (p < 0.0 && q > 0.0);
    (opposite(o1, o2) && opposite(o3, o4))
        || (o1 == 0.0 && on_collinear_segment(a, b, c))
        || (o2 == 0.0 && on_collinear_segment(a, b, d))
        || (o3 == 0.0 && on_collinear_segment(c, d, a))
        || (o4 == 0.0 && on_collinear_segment(c, d, b))
}

/// Whether the edges `prev → cur` and `cur → next` overlap: collinear and `prev`,
/// `next` on the same side of `cur` (exact; the vertices are pairwise distinct
/// from `cur`).
fn folds_back(prev: Pt, cur: Pt, next: Pt) -> bool {
    orient(prev, cur, next) == 0.0
        && prev[0].partial_cmp(&cur[0]) == next[0].partial_cmp(&cur[0])
        && prev[1].partial_cmp(&cur[1]) == next[1].partial_cmp(&cur[1])
}

/// The pair as (smaller, larger).
fn ordered(i: usize, j: usize) -> (usize, usize) {
    (i.min(j), i.max(j))
}

/// Whether edges `i` and `j` (of `n`) meet, by the rules in the module docs.
pub(super) fn edges_meet(p: &[Pt], i: usize, j: usize) -> bool {
    let n = p.len();
    let (i, j) = ordered(i, j);
    let shared = if j == i + 1 {
        Some(j)
    } else if i == 0 && j == n - 1 {
        Some(0)
    } else {
        None
    };
    match shared {
        Some(k) => folds_back(p[(k + n - 1) % n], p[k], p[(k + 1) % n]),
        None => segments_meet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]),
    }
}

/// An edge with its endpoints in sweep order (`l` before `r` lexicographically).
#[derive(Debug, Clone, Copy)]
struct Seg {
    l: Pt,
    r: Pt,
}

/// An edge in the sweep status, ordered by its height along the sweep line.
#[derive(Debug, Clone, Copy)]
struct Active<'a> {
    segs: &'a [Seg],
    e: usize,
}

/// Where `p` lies relative to `s` along the sweep line through `p` (`p` within
/// `s`'s span): `Greater` if above, `Less` if below, `None` if on `s`'s line.
fn side(s: &Seg, p: Pt) -> Option<Ordering> {
    let o = orient(s.l, s.r, p);
    if o > 0.0 {
        Some(Ordering::Greater)
    } else if o < 0.0 {
        Some(Ordering::Less)
    } else {
        None
    }
}

impl Ord for Active<'_> {
    /// Height order of two edges that are both on the sweep line. Exact, and the
    /// same at every sweep position for edges that do not meet. When the exact
    /// answer is "they touch" (which the neighbour tests then report), the edge
    /// indices break the tie so that the order stays antisymmetric.
    fn cmp(&self, other: &Self) -> Ordering {
        let (s, t) = (self.e, other.e);
        if s == t {
            return Ordering::Equal;
        }
        let (a, b) = (&self.segs[s], &self.segs[t]);
        let by_geometry = match lex(a.l, b.l) {
            // The edge starting later is placed by its left endpoint.
            Ordering::Greater => side(b, a.l),
            Ordering::Less => side(a, b.l).map(Ordering::reverse),
            // A shared left endpoint: by the turn between the two edges.
            Ordering::Equal => side(b, a.r),
        };
        by_geometry.unwrap_or_else(|| s.cmp(&t))
    }
}

impl PartialOrd for Active<'_> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Active<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.e == other.e
    }
}

impl Eq for Active<'_> {}

/// A pair of edges of the ring `v` that meet (see the module docs), as
/// `(i, j)` with `i < j`, or `None` if the ring is simple.
///
/// Requires `v.len() >= 3` and no two cyclically consecutive vertices equal.
/// Exact for the `f32` coordinates; O(n log n) time, O(n) memory.
pub(super) fn meeting_edges(v: &[Vec2]) -> Option<(usize, usize)> {
    let n = v.len();
    debug_assert!(n >= 3, "a ring needs 3 vertices");
    let p: Vec<Pt> = v.iter().copied().map(to_pt).collect();
    let prev = |k: usize| (k + n - 1) % n;

    // Adjacent edges folding back onto each other.
    if let Some(k) = (0..n).find(|&k| folds_back(p[prev(k)], p[k], p[(k + 1) % n])) {
        return Some(ordered(prev(k), k));
    }

    // A repeated (non-consecutive) vertex: the two edges starting there meet.
    let mut by_position: Vec<usize> = (0..n).collect();
    by_position.sort_unstable_by(|&a, &b| lex(p[a], p[b]));
    if let Some(w) = by_position.windows(2).find(|w| p[w[0]] == p[w[1]]) {
        return Some(ordered(w[0], w[1]));
    }

    sweep(&p, &by_position)
}

/// The Shamos–Hoey sweep over the ring `p`, its vertices visited in
/// lexicographic order `by_position`: the first pair of edges found to meet.
/// Only adjacent edges may share endpoints (the caller has ruled out
/// fold-backs and repeated vertices).
fn sweep(p: &[Pt], by_position: &[usize]) -> Option<(usize, usize)> {
    let n = p.len();
    let prev = |k: usize| (k + n - 1) % n;
    let starts_left: Vec<bool> = (0..n)
        .map(|i| lex(p[i], p[(i + 1) % n]) == Ordering::Less)
        .collect();
    let segs: Vec<Seg> = (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            if starts_left[i] {
                Seg { l: a, r: b }
            } else {
                Seg { l: b, r: a }
            }
        })
        .collect();
    let finite = p.iter().flatten().all(|c| c.is_finite());
    let mut status: BTreeSet<Active<'_>> = BTreeSet::new();
    let meet = |a: Active<'_>, b: Active<'_>| edges_meet(p, a.e, b.e).then(|| ordered(a.e, b.e));

    for &k in by_position {
        // Vertex k ends edge prev(k) and starts edge k; each either ends here
        // (k is its right endpoint) or begins here. Endings go first.
        let incident = [(prev(k), !starts_left[prev(k)]), (k, starts_left[k])];
        for &(e, k_is_left) in &incident {
            if k_is_left {
                continue;
            }
            let key = Active { segs: &segs, e };
            let (below, above) = neighbours(&status, key);
            let removed = status.remove(&key);
            debug_assert!(removed || !finite, "edge {e} lost from the sweep status");
            if let (Some(a), Some(b)) = (below, above) {
                if let Some(pair) = meet(a, b) {
                    return Some(pair);
                }
            }
        }
        for &(e, k_is_left) in &incident {
            if !k_is_left {
                continue;
            }
            let key = Active { segs: &segs, e };
            status.insert(key);
            let (below, above) = neighbours(&status, key);
            for other in [below, above].into_iter().flatten() {
                if let Some(pair) = meet(key, other) {
                    return Some(pair);
                }
            }
        }
    }
    None
}

/// The edges just below and just above `key` in the sweep status (`key`
/// itself excluded, whether or not it is there).
fn neighbours<'a>(
    status: &BTreeSet<Active<'a>>,
    key: Active<'a>,
) -> (Option<Active<'a>>, Option<Active<'a>>) {
    let below = status.range(..key).next_back().copied();
    let above = status.range((Excluded(key), Unbounded)).next().copied();
    (below, above)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Exact O(n²) reference: the first pair (in index order) that meets.
    pub(in crate::world::polygon) fn brute_force(v: &[Vec2]) -> Option<(usize, usize)> {
        let p: Vec<Pt> = v.iter().copied().map(to_pt).collect();
        let n = p.len();
        (0..n)
            .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
            .find(|&(i, j)| edges_meet(&p, i, j))
    }

    /// Whether edges `i` and `j` of `v` meet (exact).
    pub(in crate::world::polygon) fn pair_meets(v: &[Vec2], (i, j): (usize, usize)) -> bool {
        let p: Vec<Pt> = v.iter().copied().map(to_pt).collect();
        i < j && j < p.len() && edges_meet(&p, i, j)
    }

    /// Drops cyclically consecutive repeats (the precondition of `meeting_edges`).
    fn dedup_ring(mut v: Vec<Vec2>) -> Vec<Vec2> {
        v.dedup();
        while v.len() > 1 && v.first() == v.last() {
            v.pop();
        }
        v
    }

    fn pts(p: &[[f32; 2]]) -> Vec<Vec2> {
        p.iter().map(|&[x, y]| Vec2::new(x, y)).collect()
    }

    /// Checks the sweep against the brute force on `v` and returns its answer.
    fn agree(v: &[Vec2]) -> Option<(usize, usize)> {
        let sweep = meeting_edges(v);
        let brute = brute_force(v);
        assert_eq!(
            sweep.is_some(),
            brute.is_some(),
            "{v:?}: {sweep:?} vs {brute:?}"
        );
        if let Some(pair) = sweep {
            assert!(pair_meets(v, pair), "{v:?}: {pair:?} do not meet");
        }
        sweep
    }

    #[test]
    fn segment_predicate_cases() {
        let p = |x: f64, y: f64| [x, y];
        // Crossing, touching at an interior point, at endpoints, apart.
        assert!(segments_meet(p(0., 0.), p(2., 2.), p(0., 2.), p(2., 0.)));
        assert!(segments_meet(p(0., 0.), p(2., 0.), p(1., 0.), p(1., 5.)));
        assert!(segments_meet(p(0., 0.), p(2., 0.), p(2., 0.), p(3., 5.)));
        assert!(!segments_meet(
            p(0., 0.),
            p(2., 0.),
            p(1., 1e-300),
            p(1., 5.)
        ));
        // Collinear: overlapping, touching end to end, disjoint.
        assert!(segments_meet(p(0., 0.), p(2., 0.), p(1., 0.), p(3., 0.)));
        assert!(segments_meet(p(0., 0.), p(0., 2.), p(0., 2.), p(0., 3.)));
        assert!(!segments_meet(p(0., 0.), p(2., 2.), p(3., 3.), p(4., 4.)));
        // Nearly parallel at f32 resolution, decided exactly.
        let e = f64::from(f32::EPSILON);
        assert!(!segments_meet(
            p(0., 0.),
            p(1., 1.),
            p(0., e),
            p(1., 1. + e)
        ));
        assert!(segments_meet(p(0., 0.), p(1., 1.), p(0., e), p(1., 1. - e)));
    }

    #[test]
    fn degenerate_rings_by_hand() {
        // Square; the same with a vertex on the opposite side (touch); a T-junction
        // of a vertical edge; collinear overlap of non-adjacent edges; a repeated
        // vertex; a fold-back; a vertex touching from the inside.
        assert_eq!(agree(&pts(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]])), None);
        assert!(agree(&pts(&[[0., 0.], [2., 0.], [2., 2.], [1., 0.], [0., 2.]])).is_some());
        assert!(agree(&pts(&[
            [0., 0.],
            [2., 0.],
            [2., 2.],
            [0., 2.],
            [0., 1.],
            [2., 1.],
            [1., 3.]
        ]))
        .is_some());
        assert!(agree(&pts(&[
            [0., 0.],
            [3., 0.],
            [3., 1.],
            [2., 1.],
            [2., 0.],
            [1., 2.]
        ]))
        .is_some());
        assert!(agree(&pts(&[
            [0., 0.],
            [2., 0.],
            [1., 1.],
            [2., 2.],
            [0., 2.],
            [1., 1.]
        ]))
        .is_some());
        assert_eq!(
            agree(&pts(&[[0., 0.], [2., 0.], [1., 0.], [1., 1.]])),
            Some((0, 1))
        );
        assert_eq!(
            agree(&pts(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.], [0., 2.]])),
            Some((3, 4))
        );
        // Vertical edges stacked on one line: simple, and overlapping.
        assert_eq!(
            agree(&pts(&[
                [0., 0.],
                [1., 0.],
                [1., 3.],
                [0., 3.],
                [0., 2.],
                [0., 1.]
            ])),
            None
        );
        assert!(agree(&pts(&[
            [0., 0.],
            [1., 1.],
            [0., 1.],
            [0., 2.],
            [1., 3.],
            [0., 3.]
        ]))
        .is_some());
        // Many edges starting at the leftmost vertex region, simple.
        assert_eq!(
            agree(&pts(&[[0., 0.], [3., -1.], [1., 0.], [3., 1.]])),
            None
        );
    }

    fn grid_ring(max_len: usize, side: i32) -> impl Strategy<Value = Vec<Vec2>> {
        prop::collection::vec((0..side, 0..side), 4..=max_len).prop_map(|c| {
            dedup_ring(
                c.into_iter()
                    .map(|(x, y)| Vec2::new(x as f32, y as f32))
                    .collect(),
            )
        })
    }

    /// Star-shaped rings around the centre of a small grid, snapped to it: often
    /// simple, often with collinear and touching edges.
    fn star_ring() -> impl Strategy<Value = Vec<Vec2>> {
        prop::collection::vec((0.0..std::f64::consts::TAU, 1u32..=6), 4..=40).prop_map(|mut c| {
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
            dedup_ring(
                c.into_iter()
                    .map(|(t, r)| {
                        let (x, y) = (f64::from(r) * t.cos(), f64::from(r) * t.sin());
                        Vec2::new(x.round() as f32, y.round() as f32)
                    })
                    .collect(),
            )
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn sweep_agrees_with_brute_force_on_grid_rings(v in grid_ring(12, 5)) {
            if v.len() >= 3 {
                agree(&v);
            }
        }

        #[test]
        fn sweep_agrees_with_brute_force_on_star_rings(v in star_ring()) {
            if v.len() >= 3 {
                agree(&v);
            }
        }

        /// Grid coordinates scaled by 0.1 (not exact in f32): the exact answer
        /// for the rounded coordinates, near-degenerate rather than degenerate.
        #[test]
        fn sweep_agrees_with_brute_force_off_grid(v in grid_ring(10, 4)) {
            let v: Vec<Vec2> = v.into_iter().map(|p| p * 0.1).collect();
            let v = dedup_ring(v);
            if v.len() >= 3 {
                agree(&v);
            }
        }
    }
}
