//! Helpers shared by the integration tests.
#![allow(dead_code)]

use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem, FieldSet};
use marcopolo::grid::CellGrid;
use marcopolo::world::Scenario;

/// Parses a scenario from TOML text, panicking with the message on error.
pub fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "test").unwrap_or_else(|e| panic!("{e}"))
}

/// Grid, problem and CPU fields of a scenario.
pub fn cpu_fields(s: &Scenario) -> (CellGrid, FieldProblem, FieldSet) {
    let grid = CellGrid::new(s);
    let problem = FieldProblem::new(s, &grid);
    let fields = CpuBackend::new().compute(&problem).unwrap();
    (grid, problem, fields)
}

/// A square area of side `side` with the given sensor tables appended.
pub fn square(side: f64, cell: f64, coverage: &str, rest: &str) -> String {
    format!(
        "[area]\npolygon = [[0.0, 0.0], [{side}, 0.0], [{side}, {side}], [0.0, {side}]]\n\
         [grid]\ncell = {cell}\n[coverage]\n{coverage}\n{rest}"
    )
}

/// A `[[sensors]]` table.
pub fn sensor(kind: &str, x: f64, y: f64, r: f64) -> String {
    format!("[[sensors]]\nkind = \"{kind}\"\nposition = [{x}, {y}]\nradius = {r}\nspeed = 1.0\n")
}

/// The shared GPU backend for tests, or `None` (printing why) when there is no
/// adapter. With `MARCOPOLO_REQUIRE_GPU=1` a missing adapter fails the test.
/// GPU tests hold the guard for their whole body, so they run one at a time.
pub fn gpu() -> Option<std::sync::MutexGuard<'static, marcopolo::fields::gpu::GpuBackend>> {
    use marcopolo::fields::gpu::{GpuBackend, GpuOptions};
    use std::sync::{Mutex, OnceLock};
    static BACKEND: OnceLock<Result<Mutex<GpuBackend>, String>> = OnceLock::new();
    let slot = BACKEND.get_or_init(|| {
        GpuBackend::new(GpuOptions::default())
            .map(Mutex::new)
            .map_err(|e| e.to_string())
    });
    match slot {
        Ok(m) => Some(m.lock().unwrap_or_else(|p| p.into_inner())),
        Err(e) => {
            if std::env::var("MARCOPOLO_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("MARCOPOLO_REQUIRE_GPU=1 but no GPU backend: {e}");
            }
            eprintln!(
                "SKIPPED: no GPU adapter ({e}); set MARCOPOLO_REQUIRE_GPU=1 to make this a failure"
            );
            None
        }
    }
}
