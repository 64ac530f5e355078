//! The ComputeFields answer, and what every answer that needs a snapshot's
//! fields shares: the scenario, its grid (cached by map) and its fields.

use super::grid_cache::GridCache;
use crate::fields::cancel::Cancel;
use crate::fields::{FieldBackend, FieldProblem, FieldSet, FIELDS};
use crate::grid::CellGrid;
use crate::service::proto;
use crate::service::wire::convert::scenario_from_snapshot;
use crate::service::wire::field_encoding::Encoding;
use crate::service::wire::field_table::WIRE_FIELDS;
use crate::service::wire::limits::Limits;
use crate::service::wire::status::ServiceError;
use crate::world::Scenario;
use std::sync::Arc;

/// The ComputeFields reply for `req` about `snapshot`.
pub(super) fn compute_fields(
    req: &proto::ComputeFieldsRequest,
    snapshot: &proto::WorldSnapshot,
    encoding: Encoding,
    limits: &Limits,
    grids: &GridCache,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<proto::ComputeFieldsResponse, ServiceError> {
    let name = backend.name().to_string();
    let (_, grid, _, mut f) = fields_for(snapshot, limits, grids, backend, cancel)?;
    let mut reply = proto::ComputeFieldsResponse {
        backend: name,
        p_track_k: f.p_track_k,
        area_coverage: f.area_coverage,
        nx: f.nx as u32,
        ny: f.ny as u32,
        cell: grid.shape.cell,
        origin: Some(proto::Point {
            x: grid.shape.origin.x,
            y: grid.shape.origin.y,
        }),
        ..Default::default()
    };
    for (spec, wire) in FIELDS.iter().zip(WIRE_FIELDS) {
        if (wire.asked)(req) {
            let shape = spec.shape(&f).into_iter().map(|d| d as u32).collect();
            // The field set is ours: its vectors move into the reply.
            let values = spec.take_f32(&mut f);
            (wire.put)(&mut reply, encoding.field(shape, values, spec.dtype.name()));
        }
    }
    Ok(reply)
}

/// A snapshot's scenario, its grid (from `grids` when its map was seen
/// lately), its problem and its fields.
pub(super) fn fields_for(
    snapshot: &proto::WorldSnapshot,
    limits: &Limits,
    grids: &GridCache,
    backend: &mut dyn FieldBackend,
    cancel: &Cancel,
) -> Result<(Scenario, Arc<CellGrid>, FieldProblem, FieldSet), ServiceError> {
    let scenario = scenario_from_snapshot(snapshot, limits)?;
    let grid = grids.grid_for(&scenario);
    let problem = FieldProblem::new(&scenario, &grid);
    let fields = backend.compute_cancellable(&problem, cancel)?;
    Ok((scenario, grid, problem, fields))
}

pub(super) fn points(ps: &[glam::Vec2]) -> Vec<proto::Point> {
    ps.iter().map(|p| proto::Point { x: p.x, y: p.y }).collect()
}
