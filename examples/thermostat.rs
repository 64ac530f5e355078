//! A thermostat as a hybrid automaton: how to model a problem other than the
//! game with `marcopolo::hybrid`. Run: `cargo run --example thermostat`.
//!
//! Modes Off and On; the temperature x flows as ẋ = −a·x (Off) or
//! ẋ = a·(h − x) (On); the heater switches on below 18 °C and off above 22 °C.
//! A noisy outdoor draft is the stochastic input, drawn by the caller.

use marcopolo::hybrid::{is_valid_time_set, Execution, HybridAutomaton};
use rand::{Rng, SeedableRng};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Off,
    On,
}

struct Thermostat {
    a: f64,
    heater: f64,
}

impl HybridAutomaton for Thermostat {
    type Mode = Mode;
    type State = f64; // temperature, °C
    type Input = f64; // draft, °C/s

    fn edges(&self) -> &[(Mode, Mode)] {
        &[(Mode::Off, Mode::On), (Mode::On, Mode::Off)]
    }

    fn guard(&self, from: Mode, _to: Mode, x: &f64, _draft: &f64) -> bool {
        match from {
            Mode::Off => *x <= 18.0,
            Mode::On => *x >= 22.0,
        }
    }

    fn flow(&self, mode: Mode, x: &mut f64, draft: &f64, dt: f64) {
        let dx = match mode {
            Mode::Off => -self.a * *x,
            Mode::On => self.a * (self.heater - *x),
        };
        *x += (dx + draft) * dt;
    }

    fn domain(&self, mode: Mode, x: &f64) -> bool {
        match mode {
            Mode::Off => *x >= 17.0,
            Mode::On => *x <= 23.0,
        }
    }
}

fn main() {
    let thermostat = Thermostat {
        a: 0.01,
        heater: 30.0,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut run = Execution::new(Mode::Off, 20.0, 0.0);
    for _ in 0..2000 {
        let draft = rng.random_range(-0.02..0.02);
        run.step(&thermostat, &draft, 1.0);
    }
    println!(
        "{} switches, now {:?} at {:.2} °C",
        run.transitions.len(),
        run.mode,
        run.state
    );
    for i in run.time_set.iter().take(5) {
        println!("  {:?} from {:.0} s to {:.0} s", i.mode, i.start, i.end);
    }
    assert!(is_valid_time_set(&run.time_set));
    assert_eq!(run.domain_violations, 0);
}
