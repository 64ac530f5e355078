//! Field-level checks shared by the scenario sections: each names the field
//! it rejects.

use super::error::ScenarioError;
use super::scenario::MAX_COORDINATE;
use glam::Vec2;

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

pub(super) fn finite(field: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ScenarioError::NonFinite {
            field: field.to_string(),
            value,
        })
    }
}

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
    Ok(v as f32)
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
