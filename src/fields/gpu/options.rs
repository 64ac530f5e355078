//! How the GPU backend chooses and uses its device.

use std::time::Duration;

/// How the backend chooses and uses its device.
#[derive(Debug, Clone)]
pub struct GpuOptions {
    /// Accept a software adapter (llvmpipe/lavapipe). `--backend gpu` does;
    /// `auto` does not.
    pub allow_software: bool,
    /// Longest wait for any one submission or read-back.
    pub timeout: Duration,
    /// Override of the storage-binding limit used for tiling (tests use a
    /// small one to force several tiles); `None` uses the device's limit.
    pub max_binding_bytes: Option<u64>,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            allow_software: true,
            timeout: Duration::from_secs(120),
            max_binding_bytes: None,
        }
    }
}
