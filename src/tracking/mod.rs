//! Tracking: what the team knows of targets from its detections — tracks
//! (the detections of one target so far, their total-least-squares line,
//! how well they observe it: SPEC §5) and data association (which track a
//! detection without a target id joins).
//!
//! Plain data and rules over it: nothing here knows the scenario file, the
//! game or the truth. The world holds tracks ([`crate::world::World`]'s
//! `tracks`), the game files its detections by these rules, and the
//! service's `Associate` RPC applies them to a client's detections.

pub mod association;
mod track;

pub use association::{Association, AssociationGate};
pub use track::{Detection, Observation, Track, TrackLine};
