//! The adapter choice and the open device: queue, compiled kernels, the sink
//! of uncaptured errors, timestamp queries, and waiting with a timeout.
//!
//! Everything here lives as long as the backend and does not depend on the
//! problem size; the sized buffers are `resources.rs`, a call's work `call.rs`.

use super::cost::Kernel;
use super::kernels::Kernels;
use super::options::GpuOptions;
use crate::fields::FieldError;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Describes the adapters wgpu can see, best first (for `auto` and messages).
pub fn adapters() -> Vec<wgpu::AdapterInfo> {
    let mut list: Vec<wgpu::AdapterInfo> =
        pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
            .iter()
            .map(|a| a.get_info())
            .collect();
    list.sort_by_key(is_software);
    list
}

/// Whether an adapter is a CPU implementation rather than a real GPU.
pub fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu
}

/// A one-line description of an adapter, e.g. `llvmpipe (Vulkan, Cpu)`.
pub(super) fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Timestamp queries around each kernel's compute pass (adapter feature
/// TIMESTAMP_QUERY): kernel `i` of [`Kernel::ALL`] writes queries `2i` (start)
/// and `2i + 1` (end).
pub(super) struct Timestamps {
    /// Two queries per kernel: the start and the end of its pass.
    pub set: wgpu::QuerySet,
    /// Where each kernel's two u64 ticks are resolved before read-back, at
    /// [`RESOLVE_STRIDE`] bytes per kernel (the resolve offset's alignment).
    pub resolve: wgpu::Buffer,
    /// Nanoseconds per tick.
    pub period: f32,
}

/// The bytes of one kernel's two ticks.
pub(super) const TICKS_BYTES: u64 = 2 * std::mem::size_of::<u64>() as u64;

/// The bytes of every kernel's ticks in the staging buffer, kernel `i` at
/// `i · TICKS_BYTES`.
pub(super) const TIMESTAMP_BYTES: u64 = Kernel::ALL.len() as u64 * TICKS_BYTES;

/// Bytes between kernels in [`Timestamps::resolve`]: a query resolve must
/// land on this alignment.
pub(super) const RESOLVE_STRIDE: u64 = wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT;

/// The open device and what goes with it for the backend's lifetime.
pub(super) struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub kernels: Kernels,
    /// Uncaptured errors and device loss, reported by the next wait.
    errors: Arc<Mutex<Vec<String>>>,
    /// Longest wait for any one submission or read-back.
    pub timeout: Duration,
    pub timestamps: Option<Timestamps>,
}

impl Gpu {
    /// Opens the best acceptable adapter and compiles the kernels.
    pub fn open(options: &GpuOptions) -> Result<Gpu, FieldError> {
        let adapter = pick_adapter(options.allow_software)?;
        let info = adapter.get_info();
        let timestamp_feature = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("marcopolo"),
            required_features: timestamp_feature,
            required_limits: capped(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| FieldError::Device(format!("cannot open {}: {e}", describe(&info))))?;
        let errors = error_sink(&device);
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let kernels = Kernels::new(&device);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(FieldError::Device(format!(
                "shader compilation failed: {err}"
            )));
        }
        let timestamps = (!timestamp_feature.is_empty()).then(|| Timestamps {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * Kernel::ALL.len() as u32,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: Kernel::ALL.len() as u64 * RESOLVE_STRIDE,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period: queue.get_timestamp_period(),
        });
        Ok(Gpu {
            device,
            queue,
            info,
            kernels,
            errors,
            timeout: options.timeout,
            timestamps,
        })
    }

    /// Fails with the errors reported since the last check, clearing them.
    pub fn check_errors(&self) -> Result<(), FieldError> {
        let mut errors = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        if errors.is_empty() {
            Ok(())
        } else {
            let message = errors.join("; ");
            errors.clear();
            Err(FieldError::Device(message))
        }
    }

    /// Waits until submission `index` completed, then checks for errors.
    pub fn wait(&self, index: wgpu::SubmissionIndex, what: &'static str) -> Result<(), FieldError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: Some(self.timeout),
            })
            .map_err(|e| match e {
                wgpu::PollError::Timeout => self.timed_out(what),
                other => FieldError::Device(format!("waiting for {what}: {other}")),
            })?;
        self.check_errors()
    }

    /// The error of a wait for `what` that ran past the timeout.
    pub fn timed_out(&self, what: &'static str) -> FieldError {
        FieldError::Timeout {
            what,
            seconds: self.timeout.as_secs_f64(),
        }
    }

    /// The compute pass of `kernel` alone, with timestamp writes at its
    /// start and end, when the adapter has them; `None` is a pass of several
    /// kernels without timestamps.
    pub fn pass_descriptor(&self, kernel: Option<Kernel>) -> wgpu::ComputePassDescriptor<'_> {
        let writes = self.timestamps.as_ref().zip(kernel).map(|(t, kernel)| {
            let i = kernel.index() as u32;
            wgpu::ComputePassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: Some(2 * i),
                end_of_pass_write_index: Some(2 * i + 1),
            }
        });
        wgpu::ComputePassDescriptor {
            label: kernel.map(Kernel::name),
            timestamp_writes: writes,
        }
    }
}

/// Largest buffer and storage binding the backend asks for: the shaders
/// index with u32 and one binding never needs more than a tile's worth.
const MAX_BUFFER_BYTES: u64 = 1 << 30;

/// The adapter's own limits (so tiles appear only where the device needs
/// them, not at wgpu's 128 MiB default), with buffers and storage bindings
/// capped at [`MAX_BUFFER_BYTES`].
fn capped(adapter: wgpu::Limits) -> wgpu::Limits {
    wgpu::Limits {
        max_buffer_size: adapter.max_buffer_size.min(MAX_BUFFER_BYTES),
        max_storage_buffer_binding_size: (adapter.max_storage_buffer_binding_size)
            .min(MAX_BUFFER_BYTES),
        ..adapter
    }
}

/// The best adapter, a real GPU before a software one; a software one only
/// when `allow_software`.
fn pick_adapter(allow_software: bool) -> Result<wgpu::Adapter, FieldError> {
    let mut candidates = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    candidates.sort_by_key(|a| is_software(&a.get_info()));
    let seen: Vec<String> = candidates.iter().map(|a| describe(&a.get_info())).collect();
    candidates
        .into_iter()
        .find(|a| allow_software || !is_software(&a.get_info()))
        .ok_or_else(|| {
            FieldError::NoAdapter(if seen.is_empty() {
                "wgpu found no adapter (is a Vulkan driver installed? on Debian: \
                 apt-get install mesa-vulkan-drivers)"
                    .to_string()
            } else {
                format!("only software adapters are present: {}", seen.join(", "))
            })
        })
}

/// Collects uncaptured errors and device loss, which wgpu reports through
/// callbacks, so the next wait can return them as a [`FieldError`].
fn error_sink(device: &wgpu::Device) -> Arc<Mutex<Vec<String>>> {
    let errors = Arc::new(Mutex::new(Vec::new()));
    let sink = errors.clone();
    device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
        sink.lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(e.to_string());
    }));
    let sink = errors.clone();
    device.set_device_lost_callback(move |reason, message| {
        sink.lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(format!("device lost ({reason:?}): {message}"));
    });
    errors
}
