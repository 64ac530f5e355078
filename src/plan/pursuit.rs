//! Pursuit deployment for fully-observed tracks: UGVs only (SPEC §6).
//!
//! The paper's policy (the default): move to the last detection, then to the
//! intersection of the LSQ line with ∂S. The alternative, `intercept`, heads
//! for the earliest point of the predicted straight track the pursuer can
//! reach before the target, then to the exit. Among UGVs not already pursuing,
//! the greatest path reward to the first waypoint wins, with w_d_pursuit.

use super::astar::{Goal, GridSearch, SearchOutcome};
use super::deploy::{Bid, Deployment, PlanContext};
use super::PlanError;
use crate::fields::ctarget::TrackCone;
use crate::world::{Polygon, PursuitStrategy};
use glam::Vec2;
use parry2d::utils::segments_intersection2d;

/// Where the track's forward ray from the apex first crosses ∂S (the apex if never).
pub fn exit_point(cone: &TrackCone, area: &Polygon) -> Vec2 {
    let (min, max) = area.bounds();
    let far = cone.origin + cone.axis * (2.0 * (max - min).length() + 1.0);
    let mut best: Option<(f32, Vec2)> = None;
    for (a, b) in area.edges() {
        if let Some(hit) = crossing(cone.origin, far, a, b) {
            let s = (hit - cone.origin).dot(cone.axis);
            if s > 1e-4 && best.is_none_or(|(bs, _)| s < bs) {
                best = Some((s, hit));
            }
        }
    }
    best.map_or(cone.origin, |b| b.1)
}

fn crossing(p: Vec2, q: Vec2, a: Vec2, b: Vec2) -> Option<Vec2> {
    segments_intersection2d(p, q, a, b, 0.0)?;
    let r = q - p;
    let s = b - a;
    let denom = r.perp_dot(s);
    if denom.abs() < 1e-12 {
        return None;
    }
    let t = (a - p).perp_dot(s) / denom;
    Some(p + r * t)
}

/// The earliest point on the predicted track a pursuer at `from` with speed
/// `speed` can reach before the target, if the pursuer is faster.
pub fn intercept_point(cone: &TrackCone, from: Vec2, speed: f32, now: f64) -> Option<Vec2> {
    let elapsed = (now - cone.last_time) as f32;
    let u = cone.axis * cone.speed;
    let d0 = cone.origin + u * elapsed.max(0.0) - from;
    let a = u.length_squared() - speed * speed;
    if a >= 0.0 {
        return None;
    }
    let (b, c) = (2.0 * d0.dot(u), d0.length_squared());
    let disc = (b * b - 4.0 * a * c).max(0.0);
    let s = (-b - disc.sqrt()) / (2.0 * a);
    Some(cone.origin + u * (elapsed.max(0.0) + s.max(0.0)))
}

/// The pursuit waypoints of `strategy` for a pursuer at `from`.
pub fn waypoints(
    strategy: PursuitStrategy,
    cone: &TrackCone,
    last_detection: Vec2,
    area: &Polygon,
    from: Vec2,
    speed: f32,
    now: f64,
) -> Vec<Vec2> {
    let exit = exit_point(cone, area);
    match strategy {
        PursuitStrategy::Paper => vec![last_detection, exit],
        PursuitStrategy::Intercept => match intercept_point(cone, from, speed, now) {
            Some(p) if area.contains(p) => vec![p, exit],
            _ => vec![exit],
        },
    }
}

/// A pursuit deployment: the chosen UGV and the bids, plus the chosen UGV's waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct PursuitPlan {
    /// Bids and choice.
    pub deployment: Deployment,
    /// Waypoints of the chosen pursuer (empty without one).
    pub waypoints: Vec<Vec2>,
}

/// Deploys a UGV to pursue the fully observed track of `target`.
/// `pursuing[j]` marks sensors already pursuing.
pub fn pursue(
    ctx: &PlanContext<'_>,
    search: &mut GridSearch,
    target: u64,
    pursuing: &[bool],
    now: f64,
) -> Result<PursuitPlan, PlanError> {
    let t = ctx.cone_index(target)?;
    let cone = ctx.problem.tracks[t];
    let track = ctx.track(target)?;
    let last = track
        .detections
        .last()
        .map(|d| d.position)
        .unwrap_or(cone.origin);
    let strategy = ctx.params.pursuit.strategy;
    let mut bids = Vec::new();
    let mut plans = Vec::new();
    for (j, sensor) in ctx.world.sensors.iter().enumerate() {
        plans.push(Vec::new());
        if !sensor.kind.can_capture() {
            bids.push(Bid::Ineligible("its kind does not capture"));
            continue;
        }
        if pursuing.get(j).copied().unwrap_or(false) {
            bids.push(Bid::Ineligible("already pursuing"));
            continue;
        }
        let points = waypoints(
            strategy,
            &cone,
            last,
            &ctx.world.area,
            sensor.position,
            sensor.speed,
            now,
        );
        let start = super::nearest_free_cell(ctx.grid, sensor.kind, sensor.position);
        let goal = super::nearest_free_cell(ctx.grid, sensor.kind, points[0]);
        let (Some(start), Some(goal)) = (start, goal) else {
            bids.push(Bid::NoFeasibleGoal);
            continue;
        };
        let rewards = ctx.reward_field(j, None, true);
        match search.search(ctx.grid, sensor.kind, start, &Goal::Cell(goal), &rewards)? {
            SearchOutcome::Found(path) => {
                let reward = rewards.path_reward(&path);
                bids.push(Bid::Path { path, reward });
                plans[j] = points;
            }
            SearchOutcome::NoPath { .. } => bids.push(Bid::NoFeasibleGoal),
        }
    }
    let deployment = Deployment::decide(ctx, target, bids);
    let waypoints = deployment
        .chosen
        .map(|j| std::mem::take(&mut plans[j]))
        .unwrap_or_default();
    Ok(PursuitPlan {
        deployment,
        waypoints,
    })
}

/// Whether a pursuer at `pursuer` captures a target at `target`.
pub fn captures(pursuer: Vec2, target: Vec2, capture_radius: f32) -> bool {
    pursuer.distance(target) <= capture_radius
}
