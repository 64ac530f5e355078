//! Detection and delivery: first-entry detections along the sensing graph
//! (and false alarms), each into its sensor's outbox, and event-triggered
//! delivery over the communication graph into the team's tracks.

use super::motion::measure;
use super::Team;
use crate::game::targets::TargetAgent;
use crate::hybrid::network::Network;
use crate::tracking::{Association, Detection};
use crate::world::Scenario;
use glam::Vec2;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeSet;

/// A detection made this step: a first-entry detection of a target, or a
/// false alarm (`target` is `None`).
pub(in crate::game) struct Sighting {
    pub(in crate::game) sensor: usize,
    pub(in crate::game) target: Option<u64>,
    /// The measured position (truth plus noise σ_z).
    pub(in crate::game) position: Vec2,
    /// The truth's count: distinct sensors that have now detected the
    /// target, delivered or not (0 for a false alarm). The team's own count
    /// is its track's [`Track::distinct_sensors`].
    pub(in crate::game) detectors: usize,
}

/// A detection delivered to the team's database this step.
pub(in crate::game) struct Delivery {
    pub(in crate::game) sensor: usize,
    /// When it was made, s.
    pub(in crate::game) detected_at: f64,
    /// Its true source (`None`: a false alarm), for the books.
    pub(in crate::game) source: Option<u64>,
    /// Where it was filed.
    pub(in crate::game) filed: Association,
}

impl Team {
    /// The proximity graphs among the sensors and toward `targets`.
    fn network(&self, scenario: &Scenario, targets: &[Vec2]) -> Network {
        let discs: Vec<(Vec2, f32)> = self
            .agents
            .iter()
            .map(|s| (s.run.state.position, s.radius))
            .collect();
        let kinds = self
            .agents
            .iter()
            .map(|s| s.automaton.kind.name())
            .collect();
        let zones = &scenario.world.zones;
        Network::build(&discs, kinds, targets, scenario.game.comm_range, |p| {
            zones.iter().any(|z| z.contains(p))
        })
    }

    /// Detections along the sensing graph G_s, with noise σ_z: first-entry
    /// detections (each entry detected with probability `p_detect`), then
    /// each sensor's false alarms. Each lands in its sensor's outbox and is
    /// returned.
    pub(in crate::game) fn detect(
        &mut self,
        scenario: &Scenario,
        targets: &[TargetAgent],
        t: f64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Sighting> {
        let active: Vec<(u64, Vec2)> = targets
            .iter()
            .filter(|t| t.is_moving())
            .map(|t| (t.id, t.run.state.position))
            .collect();
        let points: Vec<Vec2> = active.iter().map(|a| a.1).collect();
        let network = self.network(scenario, &points);
        let sigma_z = scenario.noise.detection;
        let mut sightings = Vec::new();
        for j in 0..self.agents.len() {
            for &seen in &network.sensing.out[j] {
                let (id, truth) = active[seen];
                if self.detected.contains(&(j, id)) || !self.sensing.detects(j, id, rng) {
                    continue;
                }
                self.detected.insert((j, id));
                let measured = measure(truth, sigma_z, rng);
                let detection = Detection {
                    t,
                    position: measured,
                    sensor: j,
                };
                self.agents[j].outbox.push((Some(id), detection));
                sightings.push(Sighting {
                    sensor: j,
                    target: Some(id),
                    position: measured,
                    detectors: self.detectors(id),
                });
            }
        }
        self.sensing.end_step();
        for j in 0..self.agents.len() {
            let (centre, radius) = (self.agents[j].run.state.position, self.agents[j].radius);
            for truth in self.sensing.false_alarms(centre, radius, rng) {
                let measured = measure(truth, sigma_z, rng);
                let detection = Detection {
                    t,
                    position: measured,
                    sensor: j,
                };
                self.agents[j].outbox.push((None, detection));
                sightings.push(Sighting {
                    sensor: j,
                    target: None,
                    position: measured,
                    detectors: 0,
                });
            }
        }
        sightings
    }

    /// Event-triggered communication over G_c: a sensor with a neighbour (or
    /// alone in the team) delivers its detections, each filed into a track
    /// by the sensor model — without ids in time order (ties: lower sensor
    /// id), as the association rule asks. Returns the tracks that changed
    /// and the deliveries.
    pub(in crate::game) fn communicate(
        &mut self,
        scenario: &Scenario,
    ) -> (BTreeSet<u64>, Vec<Delivery>) {
        let mut changed = BTreeSet::new();
        if self.agents.iter().all(|s| s.outbox.is_empty()) {
            return (changed, Vec::new());
        }
        let network = self.network(scenario, &[]);
        let mut delivered = Vec::new();
        for j in 0..self.agents.len() {
            let connected = self.agents.len() == 1 || !network.communication.out[j].is_empty();
            if connected {
                let outbox = std::mem::take(&mut self.agents[j].outbox);
                delivered.extend(outbox.into_iter().map(|(source, d)| (j, source, d)));
            }
        }
        if !self.sensing.knows_ids() {
            delivered.sort_by(|a, b| a.2.t.total_cmp(&b.2.t).then(a.0.cmp(&b.0)));
        }
        let deliveries: Vec<Delivery> = delivered
            .into_iter()
            .map(|(sensor, source, detection)| {
                let filed = self.sensing.file(&mut self.known, source, detection);
                changed.insert(filed.track());
                Delivery {
                    sensor,
                    detected_at: detection.t,
                    source,
                    filed,
                }
            })
            .collect();
        if !changed.is_empty() {
            self.knowledge_version += 1;
        }
        (changed, deliveries)
    }
}
