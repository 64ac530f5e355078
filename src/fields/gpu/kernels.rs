//! The compute pipelines, one per WGSL kernel in `shaders/`, each compiled
//! from `common.wgsl` followed by the kernel's own file, and the workgroup
//! size they share with the host's dispatch counts.
//!
//! The shader text is public (hidden from the docs) only for
//! `tests/gpu_layout.rs`, which parses it with naga.

use std::borrow::Cow;

/// Invocations per workgroup of every kernel. The WGSL declares
/// `override WORKGROUP_SIZE: u32;` without a value: this constant is the only
/// one, set when each pipeline is created and used for dispatch counts.
pub const WORKGROUP_SIZE: u32 = 256;

/// The name of the pipeline-overridable constant [`WORKGROUP_SIZE`] sets.
#[doc(hidden)]
pub const WORKGROUP_SIZE_OVERRIDE: &str = "WORKGROUP_SIZE";

const COMMON: &str = include_str!("../../../shaders/common.wgsl");

/// Kernel names and sources, in dispatch order.
#[doc(hidden)]
pub const SOURCES: [(&str, &str); 6] = [
    ("depth", include_str!("../../../shaders/depth.wgsl")),
    ("tables", include_str!("../../../shaders/tables.wgsl")),
    ("finalize", include_str!("../../../shaders/finalize.wgsl")),
    ("gain", include_str!("../../../shaders/gain.wgsl")),
    ("track", include_str!("../../../shaders/track.wgsl")),
    ("area", include_str!("../../../shaders/area.wgsl")),
];

/// The full WGSL text of a kernel: the common part, then the kernel.
#[doc(hidden)]
pub fn source(kernel: &str) -> Option<String> {
    SOURCES
        .iter()
        .find(|(name, _)| *name == kernel)
        .map(|(_, src)| format!("{COMMON}\n{src}"))
}

/// One pipeline per kernel, entry point `main`, bind group 0 laid out by wgpu
/// from the shader (`layout: None`).
pub(super) struct Kernels {
    pub depth: wgpu::ComputePipeline,
    pub tables: wgpu::ComputePipeline,
    pub finalize: wgpu::ComputePipeline,
    pub gain: wgpu::ComputePipeline,
    pub track: wgpu::ComputePipeline,
    pub area: wgpu::ComputePipeline,
}

impl Kernels {
    /// Compiles every kernel. Shader errors surface through the caller's error scope.
    pub fn new(device: &wgpu::Device) -> Kernels {
        let constants = [(WORKGROUP_SIZE_OVERRIDE, WORKGROUP_SIZE as f64)];
        let build = |name: &str| {
            let text = source(name).expect("kernel names are the SOURCES table's");
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(Cow::Owned(text)),
            });
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                cache: None,
            })
        };
        Kernels {
            depth: build("depth"),
            tables: build("tables"),
            finalize: build("finalize"),
            gain: build("gain"),
            track: build("track"),
            area: build("area"),
        }
    }
}
