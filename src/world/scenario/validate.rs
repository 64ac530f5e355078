//! Field-level checks shared by the scenario sections: each names the field
//! it rejects.
//!
//! Files hold f64, but nearly everything runs in f32 (fields, geometry, the
//! game's positions and speeds). A value that passes an f64 check can still
//! break in f32: 1e300 becomes infinity, 1e-50 becomes 0, and 0.99999999
//! becomes one. So every helper checks the value *after* the conversion to
//! the type that is used, and the f32-returning ones return that checked
//! f32: a caller never casts an unchecked value itself.

use super::error::ScenarioError;
use glam::Vec2;

/// Largest coordinate magnitude accepted: fields run in f32, and beyond this a
/// cell centre would lose sub-millimetre precision.
pub const MAX_COORDINATE: f64 = 1.0e6;

pub(super) fn point(field: &str, p: [f64; 2]) -> Result<Vec2, ScenarioError> {
    let x = coordinate(&format!("{field}.x"), p[0])?;
    let y = coordinate(&format!("{field}.y"), p[1])?;
    Ok(Vec2::new(x, y))
}

pub(super) fn coordinate(field: &str, value: f64) -> Result<f32, ScenarioError> {
    let v = finite(field, value)?;
    if v.abs() > MAX_COORDINATE {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: "a coordinate within ±1e6",
        });
    }
    Ok(v as f32)
}

/// A finite number that stays finite in f32 (every value of a scenario is
/// used in f32, or compared with one). Returns the f64: callers that keep a
/// time or a duration in f64 need it exact.
pub(super) fn finite(field: &str, value: f64) -> Result<f64, ScenarioError> {
    if !value.is_finite() {
        return Err(ScenarioError::NonFinite {
            field: field.to_string(),
            value,
        });
    }
    if !(value as f32).is_finite() {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value,
            expected: "a number within the single-precision (f32) range, ±3.4e38",
        });
    }
    Ok(value)
}

/// A finite f32: [`finite`], converted.
pub(super) fn finite_f32(field: &str, value: f64) -> Result<f32, ScenarioError> {
    finite(field, value).map(|v| v as f32)
}

/// A size, radius, speed or weight: positive and at most 1e6, and still a
/// positive (normal) number once converted to f32, which it is returned as:
/// 1e-50 would be 0 in f32, and 1e-40 a subnormal whose reciprocal overflows.
pub(super) fn positive(field: &str, value: f64) -> Result<f32, ScenarioError> {
    let v = finite(field, value)?;
    if v <= 0.0 {
        return Err(ScenarioError::NonPositive {
            field: field.to_string(),
            value: v,
        });
    }
    if v > MAX_COORDINATE {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: "a value up to 1e6",
        });
    }
    let single = v as f32;
    if !single.is_normal() {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: "a value that stays positive in single precision (f32), at least 1.2e-38",
        });
    }
    Ok(single)
}

/// A probability strictly between 0 and 1, in f64 and in f32 (0.99999999
/// rounds to 1 in f32, 1e-50 to 0).
pub(super) fn open_unit(field: &str, value: f64) -> Result<f32, ScenarioError> {
    let v = finite(field, value)?;
    if !(v > 0.0 && v < 1.0) {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: "a probability strictly between 0 and 1",
        });
    }
    let single = v as f32;
    if !(single > 0.0 && single < 1.0) {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: v,
            expected: "a probability strictly between 0 and 1 that stays so in single \
                       precision (f32): it rounds to 0 or 1",
        });
    }
    Ok(single)
}

/// An angle in degrees, returned in f32 radians, that must lie in
/// (0, `max_deg`) (or (0, `max_deg`] when `inclusive`) both as written and
/// after the conversion: a half-angle just below 90° rounds to π/2 in f32,
/// where tan β turns negative and a cone comes out empty.
pub(super) fn angle_deg(
    field: &str,
    value: f64,
    max_deg: f64,
    inclusive: bool,
    expected: &'static str,
) -> Result<f32, ScenarioError> {
    let deg = finite(field, value)?;
    let below = |x: f64, max: f64| if inclusive { x <= max } else { x < max };
    let refuse = || ScenarioError::OutOfRange {
        field: field.to_string(),
        value: deg,
        expected,
    };
    if !(deg > 0.0 && below(deg, max_deg)) {
        return Err(refuse());
    }
    let rad = deg.to_radians() as f32;
    let max = max_deg.to_radians() as f32;
    if !(rad > 0.0 && if inclusive { rad <= max } else { rad < max }) {
        return Err(refuse());
    }
    Ok(rad)
}

pub(super) fn int_range(
    field: &str,
    value: i64,
    min: i64,
    max: i64,
    expected: &'static str,
) -> Result<u32, ScenarioError> {
    if value < min || value > max {
        return Err(ScenarioError::OutOfRange {
            field: field.to_string(),
            value: value as f64,
            expected,
        });
    }
    Ok(value as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_refuses_what_f32_rounds_to_zero_and_returns_the_f32() {
        assert_eq!(positive("r", 2.5).unwrap(), 2.5f32);
        for tiny in [1e-50, 1e-40, 1e-39] {
            let e = positive("r", tiny).unwrap_err();
            assert_eq!(e.field(), "r");
            assert!(e.to_string().contains("single precision"), "{e}");
        }
        assert!(positive("r", 1.2e-38).is_ok());
    }

    #[test]
    fn finite_refuses_what_f32_rounds_to_infinity() {
        assert!(finite("x", 3.0e38).is_ok());
        let e = finite("x", 1e300).unwrap_err();
        assert!(matches!(e, ScenarioError::OutOfRange { .. }), "{e:?}");
        assert!(e.to_string().contains("x: 1e300"), "{e}");
        assert!(matches!(
            finite("x", f64::NAN),
            Err(ScenarioError::NonFinite { .. })
        ));
    }

    #[test]
    fn open_unit_checks_the_f32_value() {
        assert_eq!(open_unit("eps", 0.2).unwrap(), 0.2f32);
        for bad in [0.99999999, 1e-50, 1.0, 0.0] {
            assert!(open_unit("eps", bad).is_err(), "{bad}");
        }
        assert!(open_unit("eps", 0.9999999).is_ok());
    }

    #[test]
    fn an_angle_just_below_its_bound_is_refused_if_f32_rounds_it_there() {
        let ok = angle_deg("b", 89.0, 90.0, false, "(0, 90)").unwrap();
        assert!(ok < std::f32::consts::FRAC_PI_2 && ok.tan() > 0.0);
        assert!(angle_deg("b", 89.999999999, 90.0, false, "(0, 90)").is_err());
        assert!(angle_deg("b", 1e-50, 90.0, false, "(0, 90)").is_err());
        assert!(angle_deg("b", 90.0, 90.0, true, "(0, 90]").is_ok());
        assert!(angle_deg("b", 90.0, 90.0, false, "(0, 90)").is_err());
    }
}
