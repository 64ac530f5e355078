//! Choosing a backend: `cpu`, `gpu` or `auto`, and falling back from a
//! failing primary backend to a secondary one.
//!
//! `auto` uses a real GPU when one is present and the CPU otherwise; a
//! software adapter (llvmpipe/lavapipe) is not a real GPU for `auto`, though
//! `gpu` accepts it. Under `auto` a GPU failure mid-run (device lost, shader
//! or validation error, timeout) is logged once and the CPU takes over.

use super::cancel::Cancel;
use super::cpu::CpuBackend;
use super::gpu::{GpuBackend, GpuOptions};
use super::{FieldBackend, FieldError, FieldProblem, FieldSet};

/// The user's backend choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BackendChoice {
    /// The rayon CPU backend.
    Cpu,
    /// The wgpu backend on any adapter, software ones included; an error without one.
    Gpu,
    /// A real GPU if present, else the CPU; falls back to the CPU on GPU failure.
    Auto,
}

impl BackendChoice {
    /// Opens the chosen backend.
    pub fn open(self) -> Result<Box<dyn FieldBackend + Send>, FieldError> {
        match self {
            BackendChoice::Cpu => Ok(Box::new(CpuBackend::new())),
            BackendChoice::Gpu => Ok(Box::new(GpuBackend::new(GpuOptions::default())?)),
            BackendChoice::Auto => {
                let options = GpuOptions {
                    allow_software: false,
                    ..GpuOptions::default()
                };
                match GpuBackend::new(options) {
                    Ok(gpu) => {
                        tracing::info!(adapter = %gpu.adapter_name(), "auto backend: using the GPU");
                        Ok(Box::new(Fallback::new(gpu, CpuBackend::new())))
                    }
                    Err(e) => {
                        tracing::info!("auto backend: using the CPU ({e})");
                        Ok(Box::new(CpuBackend::new()))
                    }
                }
            }
        }
    }
}

/// Runs `primary` until it fails once, then `secondary` for good, logging the
/// switch once. Names itself after whichever backend is active.
pub struct Fallback<P, S> {
    primary: Option<P>,
    secondary: S,
}

impl<P: FieldBackend, S: FieldBackend> Fallback<P, S> {
    /// Starts on `primary`.
    pub fn new(primary: P, secondary: S) -> Self {
        Fallback {
            primary: Some(primary),
            secondary,
        }
    }

    /// Whether the primary failed and was dropped.
    pub fn fell_back(&self) -> bool {
        self.primary.is_none()
    }
}

impl<P: FieldBackend, S: FieldBackend> FieldBackend for Fallback<P, S> {
    fn name(&self) -> &str {
        match &self.primary {
            Some(p) => p.name(),
            None => self.secondary.name(),
        }
    }

    fn compute_cancellable(
        &mut self,
        problem: &FieldProblem,
        cancel: &Cancel,
    ) -> Result<FieldSet, FieldError> {
        if let Some(primary) = &mut self.primary {
            match primary.compute_cancellable(problem, cancel) {
                Ok(fields) => return Ok(fields),
                // Bad input fails on every backend, and a cancelled request
                // is no device failure: report them, do not switch.
                Err(
                    e @ (FieldError::ShapeMismatch { .. }
                    | FieldError::Invalid(_)
                    | FieldError::Cancelled),
                ) => return Err(e),
                Err(e) => {
                    tracing::warn!(
                        "{} backend failed ({e}); falling back to the {} backend for the rest of the run",
                        primary.name(),
                        self.secondary.name()
                    );
                    self.primary = None;
                }
            }
        }
        self.secondary.compute_cancellable(problem, cancel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::CellGrid;
    use crate::world::synthetic::square_world;

    /// A backend that fails like a lost device.
    struct Broken {
        calls: usize,
    }

    impl FieldBackend for Broken {
        fn name(&self) -> &str {
            "broken"
        }
        fn compute_cancellable(
            &mut self,
            _: &FieldProblem,
            _: &Cancel,
        ) -> Result<FieldSet, FieldError> {
            self.calls += 1;
            Err(FieldError::Device("device lost (test)".into()))
        }
    }

    #[test]
    fn a_failing_primary_hands_over_to_the_secondary_once() {
        let s = square_world(16, 3, 30, 64, 1);
        let grid = CellGrid::new(&s);
        let problem = FieldProblem::new(&s, &grid);
        let mut backend = Fallback::new(Broken { calls: 0 }, CpuBackend::new());
        assert_eq!(backend.name(), "broken");
        let first = backend.compute(&problem).unwrap();
        assert!(backend.fell_back());
        assert_eq!(backend.name(), "cpu");
        let second = backend.compute(&problem).unwrap();
        assert!(first.same_bits(&second));
        assert!(first.same_bits(&CpuBackend::new().compute(&problem).unwrap()));
    }

    /// A backend whose request is cancelled while it computes.
    struct CancelledMidway;

    impl FieldBackend for CancelledMidway {
        fn name(&self) -> &str {
            "cancelled midway"
        }
        fn compute_cancellable(
            &mut self,
            _: &FieldProblem,
            cancel: &Cancel,
        ) -> Result<FieldSet, FieldError> {
            cancel.cancel();
            cancel.check().map(|_| unreachable!())
        }
    }

    #[test]
    fn a_cancelled_request_is_passed_on_and_keeps_the_primary() {
        let s = square_world(16, 3, 30, 64, 1);
        let grid = CellGrid::new(&s);
        let problem = FieldProblem::new(&s, &grid);
        let mut backend = Fallback::new(CancelledMidway, CpuBackend::new());
        let cancel = Cancel::new();
        let stopped = backend.compute_cancellable(&problem, &cancel);
        assert!(matches!(stopped, Err(FieldError::Cancelled)), "{stopped:?}");
        assert!(cancel.is_cancelled(), "the primary got another flag");
        assert!(!backend.fell_back(), "a cancellation counted as a failure");
    }

    #[test]
    fn bad_input_is_reported_not_fallen_back_from() {
        let s = square_world(16, 3, 30, 64, 1);
        let grid = CellGrid::new(&s);
        let mut problem = FieldProblem::new(&s, &grid);
        problem.free[0].pop();
        let mut backend = Fallback::new(CpuBackend::new(), CpuBackend::new());
        assert!(matches!(
            backend.compute(&problem),
            Err(FieldError::ShapeMismatch { .. })
        ));
        assert!(!backend.fell_back());
    }
}
