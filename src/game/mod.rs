//! The game (SPEC §7, the paper's Figure 3): targets crossing S, sensors
//! detecting them, investigation and pursuit deployments, captures.
//!
//! Built on [`crate::hybrid`]: every target and sensor is an
//! [`Execution`](crate::hybrid::Execution) of [`target::TargetAutomaton`] or
//! [`sensor::SensorAutomaton`], and the team is a mobile hybrid network whose
//! communication and sensing graphs are rebuilt every step. Each step follows
//! Figure 3: targets (heading changes, motion, noise), then sensors (map
//! refresh, motion with one-step collision look-ahead, detection, network
//! update, captures), then deployments on new detections. All randomness
//! comes from one ChaCha8 generator seeded by `[game] seed`: the same scenario
//! and seed give the same run, trace and summary.
//!
//! The game keeps the books; every field, route and deployment decision comes
//! from a [`Planner`](crate::plan::Planner):
//! [`LocalPlanner`](crate::plan::LocalPlanner) in this process, or the
//! service's `RemotePlanner` over gRPC, with the same results.
//!
//! Each part steps its own state and returns what happened: `targets.rs`
//! (drawing and moving targets), `team.rs` (the sensors and the shared track
//! database), `sensing.rs` (missed detections, false alarms, how detections
//! are filed into tracks), `deploy.rs` (who is on which target),
//! `capture.rs` (who captures); `run/` is the loop that applies it all in
//! SPEC §7's order and tells every event (`events.rs`) to the sinks of
//! `sinks.rs`: the
//! trace (`trace.rs`, with the optional field records of `trace_fields.rs`),
//! the summary (`summary.rs`), the scoring books (`books.rs`) and a
//! controller's interval; `state.rs` is the game seen from outside.
//!
//! Modelling choices where SPEC is silent (documented in docs/reference/sim.md too):
//! detections travel over G_c and are held by a sensor with no neighbour
//! until it has one; the team's knowledge is shared (the paper's sensors are
//! fully connected); a sensor back in Sensing watches from where it is; any
//! UGV within the capture radius captures (`[pursuit] capture = "any"`,
//! Figure 3), or only targets the team knows from k distinct sensors
//! (`"observed"`), and the capture is the pursuer's when the target's own
//! pursuer is within reach; an investigation succeeds at the k-th distinct
//! detection if the investigating sensor makes it; velocity noise that would
//! break v·v₀ > 0 is dropped for that step, and a speed that noise pushes out
//! of [v_min, v_max] is reflected back into it.

mod books;
mod capture;
pub mod control;
mod deploy;
mod events;
mod run;
pub mod sensing;
pub mod sensor;
mod sinks;
mod state;
mod summary;
pub mod target;
mod targets;
mod team;
#[cfg(test)]
mod third_kind;
pub mod trace;
pub mod trace_fields;

pub use run::{Game, GameError, Interval, PlayError, Played};
pub use state::{FinalState, SensorView, TargetView};
pub use trace::{Record, SensingStats, Summary};
