//! The mobile hybrid network Σ = (I, A, G_c, G_s, G_h) of SPEC §1: agents with
//! positions, and three directed proximity graphs rebuilt every step.
//!
//! - communication G_c: i → j when within comm range and neither endpoint is
//!   inside a comm-poor zone;
//! - sensing G_s: sensor → target when the target is inside the sensing disc;
//! - control G_h: only where a communication or sensing edge exists (the game
//!   uses none: the paper's sensors do not move in formation).

use glam::Vec2;

/// A directed graph over agent ids as sorted adjacency lists.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Graph {
    /// `out[i]` = the heads of i's edges, ascending.
    pub out: Vec<Vec<usize>>,
}

impl Graph {
    /// An empty graph on `n` nodes.
    pub fn empty(n: usize) -> Graph {
        Graph {
            out: vec![Vec::new(); n],
        }
    }
}

/// Σ at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// Communication graph among sensors.
    pub communication: Graph,
    /// Sensing graph, sensors → targets (heads index targets).
    pub sensing: Graph,
    /// Control graph (a subgraph of communication ∪ sensing).
    pub control: Graph,
    /// Automaton type of each agent, for Definition 3.
    pub kinds: Vec<&'static str>,
}

impl Network {
    /// Builds the proximity graphs. `in_zone(p)` tells whether p lies in a
    /// comm-poor zone; `targets` are the positions of active targets.
    pub fn build(
        sensors: &[(Vec2, f32)],
        kinds: Vec<&'static str>,
        targets: &[Vec2],
        comm_range: f32,
        in_zone: impl Fn(Vec2) -> bool,
    ) -> Network {
        let n = sensors.len();
        let silent: Vec<bool> = sensors.iter().map(|(p, _)| in_zone(*p)).collect();
        let mut communication = Graph::empty(n);
        for i in 0..n {
            for j in 0..n {
                if i != j
                    && !silent[i]
                    && !silent[j]
                    && sensors[i].0.distance(sensors[j].0) <= comm_range
                {
                    communication.out[i].push(j);
                }
            }
        }
        let mut sensing = Graph::empty(n);
        for (i, (p, r)) in sensors.iter().enumerate() {
            for (t, q) in targets.iter().enumerate() {
                if p.distance(*q) <= *r {
                    sensing.out[i].push(t);
                }
            }
        }
        Network {
            communication,
            sensing,
            control: Graph::empty(n),
            kinds,
        }
    }

    /// Definition 3: uniform when every agent runs the same automaton.
    pub fn is_uniform(&self) -> bool {
        self.kinds.windows(2).all(|w| w[0] == w[1])
    }

    /// Definition 4: synchronous when agents switch modes only together;
    /// `switched[i]` says whether agent i switched in the last step.
    pub fn is_synchronous_step(switched: &[bool]) -> bool {
        switched.iter().all(|&s| s) || switched.iter().all(|&s| !s)
    }
}
