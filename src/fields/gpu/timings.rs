//! What one GPU evaluation measured, phase by phase and kernel by kernel.

use super::cost::Kernel;
use std::time::Duration;

/// Wall time of the last call's phases, measured on the host around waits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GpuTimings {
    /// Sizing, allocating if the size changed, and queueing the inputs that
    /// changed (the first submission carries them to the device).
    pub upload: Duration,
    /// Submissions until they completed, as the host saw it (the upload's
    /// transfer included).
    pub compute: Duration,
    /// Kernel time measured on the device with timestamp queries, when the
    /// adapter supports them: the sum of [`GpuTimings::kernels`].
    pub device_compute: Option<Duration>,
    /// Each kernel's device time, in [`Kernel::ALL`] order, summed over the
    /// tiles, when the adapter supports timestamp queries (each kernel then
    /// runs in its own compute pass with a timestamp at its start and end).
    pub kernels: Option<[(Kernel, Duration); Kernel::ALL.len()]>,
    /// Copying out of the mapped staging buffer and expanding the
    /// (track, radius) planes into the per-(track, sensor) outputs.
    pub readback: Duration,
    /// Bytes of field data copied back from the device (timestamps excluded).
    pub readback_bytes: u64,
    /// Tiles used for sensors and for (track, radius) planes.
    pub tiles: (u32, u32),
}
