//! The compute pipelines, one per WGSL kernel in `shaders/`, each compiled
//! from `common.wgsl` followed by the kernel's own file.

use std::borrow::Cow;

const COMMON: &str = include_str!("../../../shaders/common.wgsl");

/// Kernel names and sources, in dispatch order.
pub const SOURCES: [(&str, &str); 6] = [
    ("depth", include_str!("../../../shaders/depth.wgsl")),
    ("tables", include_str!("../../../shaders/tables.wgsl")),
    ("finalize", include_str!("../../../shaders/finalize.wgsl")),
    ("gain", include_str!("../../../shaders/gain.wgsl")),
    ("track", include_str!("../../../shaders/track.wgsl")),
    ("area", include_str!("../../../shaders/area.wgsl")),
];

/// The full WGSL text of a kernel: the common part, then the kernel.
pub fn source(kernel: &str) -> Option<String> {
    SOURCES
        .iter()
        .find(|(name, _)| *name == kernel)
        .map(|(_, src)| format!("{COMMON}\n{src}"))
}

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
                compilation_options: Default::default(),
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
