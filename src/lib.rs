//! # marcopolo
//!
//! Cooperative multi-target tracking by heterogeneous mobile robot sensors:
//! UGVs and UAVs detect, track and capture targets crossing a polygonal area
//! with convex obstacles and comm-poor zones.
//!
//! The crate follows the data flow scenario → world → grid → fields → plan →
//! game, one module per layer (ARCHITECTURE.md has the map):
//! - [`world`]: scenario files, the validated world (area, obstacles, zones,
//!   sensors, tracks), its geometry and the sensor-kind table;
//! - [`tracking`]: tracks, their line and observation level, data
//!   association;
//! - [`grid`]: the uniform cell decomposition, free masks per kind and
//!   connectivity;
//! - [`fields`]: track coverage P_S^k, gain, area coverage, C-target and P_R
//!   fields, behind the [`fields::FieldBackend`] trait (a rayon CPU reference
//!   backend and a wgpu one);
//! - [`plan`]: decisions (SPEC §6): A*, the reward, investigation, sweep,
//!   pursuit, placement, and the [`plan::Planner`] seam the game calls;
//! - [`hybrid`]: hybrid automata, executions and Σ's proximity graphs;
//! - [`game`]: the paper's game (SPEC §7) and its trace;
//! - [`render`]: Figure 2-style SVG and PNG; [`view`]: the HTML replay page;
//! - [`service`]: the gRPC service and the planner that calls it;
//! - [`stats`]: means of per-run values with Student-t intervals, paired differences;
//! - [`io`]: NumPy output.
//!
//! ```
//! use marcopolo::fields::{cpu::CpuBackend, FieldBackend, FieldProblem};
//! use marcopolo::grid::CellGrid;
//! use marcopolo::world::Scenario;
//!
//! let scenario = Scenario::from_toml_str(r#"
//!     [area]
//!     polygon = [[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]]
//!     [grid]
//!     cell = 2.0
//!     [coverage]
//!     k = 1
//!     n_theta = 90
//!     n_rho = 256
//!     [[sensors]]
//!     kind = "uav"
//!     position = [20.0, 20.0]
//!     radius = 5.0
//!     speed = 3.0
//! "#, "example").unwrap();
//! let grid = CellGrid::new(&scenario);
//! let fields = CpuBackend::new().compute(&FieldProblem::new(&scenario, &grid)).unwrap();
//! // One disc in a square of side s: P_S^1 = 2πr / 4s (Cauchy–Crofton).
//! let expected = 2.0 * std::f64::consts::PI * 5.0 / 160.0;
//! assert!((fields.p_track_k - expected).abs() / expected < 0.02);
//! ```

#![warn(missing_docs)]

pub mod fields;
pub mod game;
pub mod grid;
pub mod hybrid;
pub mod io;
pub mod plan;
pub mod render;
pub mod service;
pub mod stats;
pub mod tracking;
pub mod view;
pub mod world;
