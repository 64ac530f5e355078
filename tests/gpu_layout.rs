//! The host structs in `fields::gpu::layout` match the WGSL structs byte for
//! byte: sizes and member offsets computed by naga from the real shader text
//! (WGSL alignment rules), not assumed. Also that the mask bits and the
//! workgroup size the host uses are the ones the shaders read.

use marcopolo::fields::gpu::kernels;
use marcopolo::fields::gpu::layout::{
    mask, LineRaw, ParamsRaw, RadiusRaw, SensorRaw, TileRaw, TrackRaw,
};
use std::mem::{offset_of, size_of};

/// A kernel's module as naga parses it (overrides left unresolved).
fn module(kernel: &str) -> naga::Module {
    let text = kernels::source(kernel).unwrap();
    naga::front::wgsl::parse_str(&text)
        .unwrap_or_else(|e| panic!("{kernel}: {}", e.emit_to_string(&text)))
}

/// (member name, offset) of a WGSL struct, and its size, per naga.
fn wgsl_layout(name: &str) -> (Vec<(String, u32)>, u32) {
    let module = module("gain");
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
            n_radii,
            hit_words,
            hits_packed,
            zero,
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
fn radius_layout_matches_wgsl() {
    check_layout!("Radius", RadiusRaw, [radius, half_width]);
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
        let module = module(name);
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
}

/// The value naga folds a `u32` WGSL `const` of common.wgsl to.
fn wgsl_u32_const(name: &str) -> u32 {
    let module = module("gain");
    let (_, constant) = (module.constants.iter())
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("const {name} not found in the shader"));
    match module.global_expressions[constant.init] {
        naga::Expression::Literal(naga::Literal::U32(value)) => value,
        ref other => panic!("{name} is not a folded u32: {other:?}"),
    }
}

#[test]
fn mask_flags_match_wgsl() {
    assert_eq!(wgsl_u32_const("MASK_INSIDE"), mask::INSIDE);
    assert_eq!(wgsl_u32_const("MASK_TARGET"), mask::TARGET);
    // The shader's `is_free` reads bit `kind`; the host sets `mask::free(kind)`.
    for kind in marcopolo::world::SensorKind::ALL {
        let k = kind.index();
        assert_eq!(mask::free(k), 1 << k);
        assert_eq!(mask::free(k) & (mask::INSIDE | mask::TARGET), 0);
    }
}

#[test]
fn every_kernel_takes_its_workgroup_size_from_the_host() {
    for (name, _) in kernels::SOURCES {
        let module = module(name);
        let (handle, o) = (module.overrides.iter())
            .find(|(_, o)| o.name.as_deref() == Some(kernels::WORKGROUP_SIZE_OVERRIDE))
            .unwrap_or_else(|| panic!("{name}: no WORKGROUP_SIZE override"));
        assert!(
            o.init.is_none(),
            "{name}: the host's value must be the only one"
        );
        let main = &module.entry_points[0];
        let x = main
            .workgroup_size_overrides
            .expect("an overridden workgroup size")[0]
            .expect("x is overridden");
        assert!(
            matches!(module.global_expressions[x], naga::Expression::Override(h) if h == handle),
            "{name}: @workgroup_size(WORKGROUP_SIZE)"
        );
    }
}
