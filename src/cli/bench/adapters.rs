//! `marcopolo bench adapters`: what wgpu sees on this machine — every
//! adapter, and for the one the GPU backend opens, the limits it uses — as
//! `vulkaninfo` would say it, so a run on an unknown machine starts by
//! recording where it ran. Not a benchmark of speed.

use marcopolo::fields::gpu::{adapters, GpuBackend, GpuOptions};
use std::process::ExitCode;

/// Arguments of `marcopolo bench adapters`.
#[derive(Debug, clap::Args)]
pub struct AdaptersArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

fn describe(info: &wgpu::AdapterInfo) -> serde_json::Value {
    serde_json::json!({
        "name": info.name,
        "vendor": format!("{:#06x}", info.vendor),
        "device": format!("{:#06x}", info.device),
        "device_type": format!("{:?}", info.device_type),
        "driver": info.driver,
        "driver_info": info.driver_info,
        "backend": format!("{:?}", info.backend),
    })
}

/// Runs `bench adapters`; fails when the GPU backend cannot open any adapter.
pub fn run(args: AdaptersArgs) -> anyhow::Result<ExitCode> {
    let all: Vec<serde_json::Value> = adapters().iter().map(describe).collect();
    let backend = GpuBackend::new(GpuOptions::default())?;
    let l = backend.device_limits();
    let limits = serde_json::json!({
        "max_buffer_size": l.max_buffer_size,
        "max_storage_buffer_binding_size": l.max_storage_buffer_binding_size,
        "max_storage_buffers_per_shader_stage": l.max_storage_buffers_per_shader_stage,
        "max_compute_workgroup_size_x": l.max_compute_workgroup_size_x,
        "max_compute_invocations_per_workgroup": l.max_compute_invocations_per_workgroup,
        "max_compute_workgroups_per_dimension": l.max_compute_workgroups_per_dimension,
    });
    let mut chosen = describe(backend.adapter_info());
    chosen["limits"] = limits;
    chosen["timestamps"] = backend.has_timestamps().into();
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "adapters": all, "chosen": chosen })
        );
    } else {
        let text = |v: &serde_json::Value| v.as_str().unwrap_or_default().to_string();
        for a in &all {
            println!(
                "adapter: {} ({}, {}), driver {} {}",
                text(&a["name"]),
                text(&a["backend"]),
                text(&a["device_type"]),
                text(&a["driver"]),
                text(&a["driver_info"])
            );
        }
        println!("chosen: {}", text(&chosen["name"]));
        println!("limits used: {}", chosen["limits"]);
        println!("device timestamps: {}", chosen["timestamps"]);
    }
    Ok(ExitCode::SUCCESS)
}
