//! A generic hybrid-automaton library (SPEC §1, the paper's Definitions 1–4):
//! automata with modes, flows, domains, guarded edges with resets and inputs,
//! an executor that records each agent's hybrid time set, and the mobile
//! hybrid network Σ with its proximity graphs ([`network`]).
//!
//! It knows nothing of targets or sensors: the game (`crate::game`) is one
//! user. To model another problem, implement [`HybridAutomaton`] (a page of
//! code; see `examples/thermostat.rs`) and drive an [`Execution`] per agent.
//!
//! Semantics: fixed-step integration. At each step the executor first takes
//! at most one enabled edge out of the current mode (edges are tried in the
//! order [`HybridAutomaton::edges`] lists them), applying its reset at the
//! current time, then flows for `dt`. Each discrete transition closes the
//! current interval [τ_i, τ'_i] at τ'_i = t and opens [τ_{i+1}, …] with
//! τ_{i+1} = t, so τ_i ≤ τ'_i = τ_{i+1} holds by construction (and is tested).
//! Inputs and disturbances (the stochastic parts) are supplied per step by the
//! caller, who owns the random generator, so runs are reproducible.

pub mod network;

use std::fmt::Debug;

/// A hybrid automaton H = (Q, X, Init, f, Dom, E, G, R) with inputs.
pub trait HybridAutomaton {
    /// Discrete modes Q.
    type Mode: Copy + Eq + Debug;
    /// Continuous state X.
    type State: Clone + Debug;
    /// Inputs and disturbances for one step (discrete and continuous).
    type Input;

    /// The edges E ⊆ Q × Q, in priority order.
    fn edges(&self) -> &[(Self::Mode, Self::Mode)];

    /// The guard G(e): whether the edge `from → to` may be taken now.
    fn guard(
        &self,
        from: Self::Mode,
        to: Self::Mode,
        state: &Self::State,
        input: &Self::Input,
    ) -> bool;

    /// The reset R(e), applied when the edge is taken.
    fn reset(
        &self,
        from: Self::Mode,
        to: Self::Mode,
        state: &mut Self::State,
        input: &Self::Input,
    ) {
        let _ = (from, to, state, input);
    }

    /// The flow f: integrates `state` over `dt` in `mode`.
    fn flow(&self, mode: Self::Mode, state: &mut Self::State, input: &Self::Input, dt: f64);

    /// The domain (invariant) Dom(q): where the state may stay in `mode`.
    fn domain(&self, mode: Self::Mode, state: &Self::State) -> bool {
        let _ = (mode, state);
        true
    }
}

/// One interval [start, end] of a hybrid time set, in one mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval<M> {
    /// The mode during the interval.
    pub mode: M,
    /// τ_i: when the interval starts, s.
    pub start: f64,
    /// τ'_i (the current time while the interval is open).
    pub end: f64,
}

/// A discrete transition taken by an execution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<M> {
    /// Time of the switch, s.
    pub t: f64,
    /// From mode.
    pub from: M,
    /// To mode.
    pub to: M,
    /// The guard's value when taken (always true; recorded so tests can check).
    pub guard: bool,
}

/// One agent's execution: its mode, state and hybrid time set.
#[derive(Debug, Clone)]
pub struct Execution<A: HybridAutomaton> {
    /// Current mode.
    pub mode: A::Mode,
    /// Current continuous state.
    pub state: A::State,
    /// Current time.
    pub t: f64,
    /// The hybrid time set so far; the last interval is open.
    pub time_set: Vec<Interval<A::Mode>>,
    /// Every transition taken.
    pub transitions: Vec<Transition<A::Mode>>,
    /// Steps that ended outside the mode's domain (a modelling error if > 0).
    pub domain_violations: usize,
}

impl<A: HybridAutomaton> Execution<A> {
    /// Starts in `mode` with `state` at time `t0`.
    pub fn new(mode: A::Mode, state: A::State, t0: f64) -> Self {
        Execution {
            mode,
            state,
            t: t0,
            time_set: vec![Interval {
                mode,
                start: t0,
                end: t0,
            }],
            transitions: Vec::new(),
            domain_violations: 0,
        }
    }

    /// Takes the first enabled edge, if any (returning it), then flows for `dt`.
    pub fn step(&mut self, automaton: &A, input: &A::Input, dt: f64) -> Option<(A::Mode, A::Mode)> {
        let taken = self.jump(automaton, input);
        self.flow(automaton, input, dt);
        taken
    }

    /// The discrete part of a step alone: takes the first enabled edge.
    pub fn jump(&mut self, automaton: &A, input: &A::Input) -> Option<(A::Mode, A::Mode)> {
        let from = self.mode;
        let &(_, to) = automaton
            .edges()
            .iter()
            .find(|&&(f, to)| f == from && automaton.guard(f, to, &self.state, input))?;
        automaton.reset(from, to, &mut self.state, input);
        self.transitions.push(Transition {
            t: self.t,
            from,
            to,
            guard: true,
        });
        if let Some(last) = self.time_set.last_mut() {
            last.end = self.t;
        }
        self.time_set.push(Interval {
            mode: to,
            start: self.t,
            end: self.t,
        });
        self.mode = to;
        Some((from, to))
    }

    /// The continuous part of a step alone: flows for `dt`.
    pub fn flow(&mut self, automaton: &A, input: &A::Input, dt: f64) {
        automaton.flow(self.mode, &mut self.state, input, dt);
        self.t += dt;
        if let Some(last) = self.time_set.last_mut() {
            last.end = self.t;
        }
        if !automaton.domain(self.mode, &self.state) {
            self.domain_violations += 1;
        }
    }

    /// Refines when a guard that is false now becomes true within the next
    /// `dt` of flow, by bisection to `tolerance`: the event time, or `None` if
    /// the guard stays false over the step. The execution itself is unchanged.
    pub fn event_time(
        &self,
        automaton: &A,
        input: &A::Input,
        dt: f64,
        tolerance: f64,
        guard: impl Fn(&A::State) -> bool,
    ) -> Option<f64> {
        let after = |h: f64| {
            let mut s = self.state.clone();
            automaton.flow(self.mode, &mut s, input, h);
            guard(&s)
        };
        if guard(&self.state) {
            return Some(self.t);
        }
        if !after(dt) {
            return None;
        }
        let (mut lo, mut hi) = (0.0, dt);
        while hi - lo > tolerance {
            let mid = 0.5 * (lo + hi);
            if after(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(self.t + hi)
    }
}

/// Checks τ_i ≤ τ'_i = τ_{i+1} over a hybrid time set.
pub fn is_valid_time_set<M>(set: &[Interval<M>]) -> bool {
    set.iter().all(|i| i.start <= i.end) && set.windows(2).all(|w| w[0].end == w[1].start)
}
