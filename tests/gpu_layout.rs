//! The host structs in `fields::gpu::layout` match the WGSL structs byte for
//! byte: sizes and member offsets computed by naga from the real shader text
//! (WGSL alignment rules), not assumed.

use marcopolo::fields::gpu::kernels;
use marcopolo::fields::gpu::layout::{LineRaw, ParamsRaw, SensorRaw, TileRaw, TrackRaw};
use std::mem::{offset_of, size_of};

/// (member name, offset) of a WGSL struct, and its size, per naga.
fn wgsl_layout(name: &str) -> (Vec<(String, u32)>, u32) {
    let text = kernels::source("gain").unwrap();
    let module = naga::front::wgsl::parse_str(&text).expect("common.wgsl parses");
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                let fields = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap(), m.offset))
                    .collect();
                return (fields, *span);
            }
        }
    }
    panic!("struct {name} not found in the shader");
}

macro_rules! check_layout {
    ($wgsl:literal, $rust:ty, [$($field:ident),* $(,)?]) => {{
        let (members, span) = wgsl_layout($wgsl);
        assert_eq!(span as usize, size_of::<$rust>(), "{} size", $wgsl);
        let rust: Vec<(String, u32)> = vec![$((stringify!($field).to_string(), offset_of!($rust, $field) as u32)),*];
        assert_eq!(members, rust, "{} member names and offsets", $wgsl);
    }};
}

#[test]
fn params_layout_matches_wgsl() {
    check_layout!(
        "Params",
        ParamsRaw,
        [
            origin,
            centre,
            cell,
            radius,
            inv_step,
            total_weight,
            nx,
            ny,
            n_theta,
            n_rho,
            k,
            n_sensors,
            n_tracks,
            has_weights,
            epsilon,
            tan_half_angle,
            apex_half_width,
            n_offsets,
            n_angles,
            cells,
            words,
            _pad0,
        ]
    );
    // A uniform struct's size must be a multiple of 16.
    assert_eq!(size_of::<ParamsRaw>() % 16, 0);
}

#[test]
fn tile_layout_matches_wgsl() {
    check_layout!("Tile", TileRaw, [offset, len, _pad0, _pad1]);
}

#[test]
fn line_layout_matches_wgsl() {
    check_layout!("Line", LineRaw, [cos, sin, first, end]);
}

#[test]
fn sensor_layout_matches_wgsl() {
    check_layout!("Sensor", SensorRaw, [position, radius, kind]);
}

#[test]
fn track_layout_matches_wgsl() {
    check_layout!(
        "Track",
        TrackRaw,
        [origin, axis, partial, _pad0, _pad1, _pad2]
    );
}

#[test]
fn every_kernel_parses_and_validates() {
    for (name, _) in kernels::SOURCES {
        let text = kernels::source(name).unwrap();
        let module = naga::front::wgsl::parse_str(&text)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(&text)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
}
