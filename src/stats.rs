//! Statistics over Monte Carlo runs (SPEC §8): the mean of per-run values with
//! a 95% interval from Student's t with n − 1 degrees of freedom, and the
//! paired difference of two seed-aligned sets of runs.
//!
//! Use it on one value per run (a run's capture rate, its mean time to capture,
//! its mean distance per sensor): runs are independent, the captures or sensors
//! inside one run are not. `report` and `compare` print these estimates. This
//! module is not a general statistics library: one confidence level, no tests
//! of hypotheses beyond "does the interval contain 0".
//!
//! ```
//! use marcopolo::stats::{paired_difference, Estimate};
//!
//! let e = Estimate::new(&[1.0, 2.0, 3.0, 4.0]).unwrap();
//! assert_eq!(e.mean, 2.5);
//! // t_{0.975, 3} = 3.182446, sd = 1.290994
//! assert!((e.half_width.unwrap() - 3.182446 * 1.290994 / 2.0).abs() < 1e-5);
//!
//! // The same seeds under two settings: the differences carry the comparison.
//! let d = paired_difference(&[0.5, 0.6, 0.7], &[0.6, 0.7, 0.8]).unwrap();
//! assert!((d.mean - 0.1).abs() < 1e-12);
//! assert!(d.half_width.unwrap() < 1e-12);
//! ```

use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The confidence level of every interval here.
pub const LEVEL: f64 = 0.95;

/// What can go wrong in an estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StatsError {
    /// No values: there is nothing to estimate.
    #[error("no values to estimate from")]
    Empty,
    /// A value is NaN or infinite.
    #[error("value {index} is not finite ({value})")]
    NotFinite {
        /// Its position in the slice.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Paired slices of different lengths (they must be aligned by seed).
    #[error("paired samples differ in length: {baseline} baseline values, {other} others")]
    LengthMismatch {
        /// Length of the baseline slice.
        baseline: usize,
        /// Length of the other slice.
        other: usize,
    },
    /// Student's t could not be built for these degrees of freedom.
    #[error("no Student t distribution with {df} degrees of freedom")]
    Distribution {
        /// The degrees of freedom asked for.
        df: usize,
    },
}

/// The mean of a sample with its spread and 95% interval of the mean.
///
/// With n = 1 there is no spread and no interval: `sd`, `half_width`, `lo`
/// and `hi` are `None` (JSON `null`), never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Number of values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Sample standard deviation (divisor n − 1); `None` for n = 1.
    pub sd: Option<f64>,
    /// Half-width of the 95% interval of the mean, t_{0.975, n−1} · sd / √n.
    pub half_width: Option<f64>,
    /// Lower end of the interval, `mean − half_width`.
    pub lo: Option<f64>,
    /// Upper end of the interval, `mean + half_width`.
    pub hi: Option<f64>,
}

impl Estimate {
    /// The estimate from a sample: an error if it is empty or holds a NaN or
    /// an infinity.
    pub fn new(values: &[f64]) -> Result<Estimate, StatsError> {
        let n = values.len();
        let first = *values.first().ok_or(StatsError::Empty)?;
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(StatsError::NotFinite { index, value });
        }
        if n == 1 {
            return Ok(Estimate {
                n,
                mean: first,
                sd: None,
                half_width: None,
                lo: None,
                hi: None,
            });
        }
        // A constant sample is exact: no rounding in its mean or a spread of 0.
        let (mean, sd) = if values.iter().all(|&v| v == first) {
            (first, 0.0)
        } else {
            let mean = values.iter().sum::<f64>() / n as f64;
            let ss = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
            (mean, (ss / (n - 1) as f64).sqrt())
        };
        let half = t_quantile(n - 1)? * sd / (n as f64).sqrt();
        Ok(Estimate {
            n,
            mean,
            sd: Some(sd),
            half_width: Some(half),
            lo: Some(mean - half),
            hi: Some(mean + half),
        })
    }

    /// The estimate of the values present (`None` entries skipped); `Ok(None)`
    /// when there are none.
    pub fn of_present(values: &[Option<f64>]) -> Result<Option<Estimate>, StatsError> {
        let present: Vec<f64> = values.iter().flatten().copied().collect();
        match Estimate::new(&present) {
            Ok(e) => Ok(Some(e)),
            Err(StatsError::Empty) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// Whether the interval lies wholly on one side of 0 (false without one).
    pub fn excludes_zero(&self) -> bool {
        matches!((self.lo, self.hi), (Some(lo), Some(hi)) if lo > 0.0 || hi < 0.0)
    }
}

/// The two-sided 95% critical value of Student's t, t_{0.975, df}.
pub fn t_quantile(df: usize) -> Result<f64, StatsError> {
    if df == 0 {
        return Err(StatsError::Distribution { df });
    }
    let t = StudentsT::new(0.0, 1.0, df as f64).map_err(|_| StatsError::Distribution { df })?;
    Ok(t.inverse_cdf(1.0 - (1.0 - LEVEL) / 2.0))
}

/// The paired difference `other − baseline` of two seed-aligned samples
/// (position i of both is the same seed): Student's t on the n differences.
pub fn paired_difference(baseline: &[f64], other: &[f64]) -> Result<Estimate, StatsError> {
    check_lengths(baseline.len(), other.len())?;
    let d: Vec<f64> = baseline.iter().zip(other).map(|(a, b)| b - a).collect();
    Estimate::new(&d)
}

/// [`paired_difference`] over the seeds where both values are present; `Ok(None)`
/// when no seed has both.
pub fn paired_difference_present(
    baseline: &[Option<f64>],
    other: &[Option<f64>],
) -> Result<Option<Estimate>, StatsError> {
    check_lengths(baseline.len(), other.len())?;
    let d: Vec<Option<f64>> = baseline
        .iter()
        .zip(other)
        .map(|(a, b)| Some((*b)? - (*a)?))
        .collect();
    Estimate::of_present(&d)
}

fn check_lengths(baseline: usize, other: usize) -> Result<(), StatsError> {
    if baseline == other {
        Ok(())
    } else {
        Err(StatsError::LengthMismatch { baseline, other })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn t_quantiles_match_the_table() {
        assert!(close(t_quantile(1).unwrap(), 12.7062, 1e-4));
        assert!(close(t_quantile(9).unwrap(), 2.262157, 1e-6));
        assert!(close(t_quantile(29).unwrap(), 2.04523, 1e-5));
        // Large df tends to the normal 1.959964.
        assert!(close(t_quantile(100_000).unwrap(), 1.959964, 1e-4));
        assert_eq!(t_quantile(0), Err(StatsError::Distribution { df: 0 }));
    }

    #[test]
    fn interval_of_ten_values_uses_t_with_nine_degrees_of_freedom() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let e = Estimate::new(&v).unwrap();
        assert_eq!(e.n, 10);
        assert!(close(e.mean, 5.5, 1e-12));
        // sd of 1..=10 is sqrt(55/6).
        let sd = (55.0f64 / 6.0).sqrt();
        assert!(close(e.sd.unwrap(), sd, 1e-12));
        let half = 2.262157 * sd / 10f64.sqrt();
        assert!(close(e.half_width.unwrap(), half, 1e-5), "{e:?}");
        assert!(close(e.lo.unwrap(), 5.5 - half, 1e-5));
        assert!(close(e.hi.unwrap(), 5.5 + half, 1e-5));
        assert!(e.excludes_zero());
    }

    #[test]
    fn two_values_use_t_with_one_degree_of_freedom() {
        let e = Estimate::new(&[0.0, 1.0]).unwrap();
        // sd = 1/√2, half = 12.7062 · (1/√2) / √2 = 6.3531.
        assert!(close(e.half_width.unwrap(), 6.3531, 1e-4), "{e:?}");
        assert!(!e.excludes_zero());
    }

    #[test]
    fn thirty_values_use_t_with_twenty_nine_degrees_of_freedom() {
        let v: Vec<f64> = (0..30).map(|i| (i % 2) as f64).collect();
        let e = Estimate::new(&v).unwrap();
        let sd = (7.5f64 / 29.0).sqrt();
        assert!(close(e.sd.unwrap(), sd, 1e-12));
        assert!(close(
            e.half_width.unwrap(),
            2.04523 * sd / 30f64.sqrt(),
            1e-6
        ));
    }

    #[test]
    fn one_value_has_no_interval_and_no_nan() {
        let e = Estimate::new(&[3.5]).unwrap();
        assert_eq!(e.n, 1);
        assert_eq!(e.mean, 3.5);
        assert_eq!((e.sd, e.half_width, e.lo, e.hi), (None, None, None, None));
        assert!(!e.excludes_zero());
        let json = serde_json::to_value(e).unwrap();
        assert!(json["half_width"].is_null() && json["lo"].is_null());
    }

    #[test]
    fn empty_and_non_finite_samples_are_errors() {
        assert_eq!(Estimate::new(&[]), Err(StatsError::Empty));
        assert_eq!(Estimate::of_present(&[None, None]), Ok(None));
        assert!(matches!(
            Estimate::new(&[1.0, f64::NAN]),
            Err(StatsError::NotFinite { index: 1, .. })
        ));
        assert!(matches!(
            Estimate::of_present(&[Some(f64::INFINITY)]),
            Err(StatsError::NotFinite { index: 0, .. })
        ));
    }

    #[test]
    fn constant_samples_have_zero_width_exactly() {
        let e = Estimate::new(&[0.1; 7]).unwrap();
        assert_eq!(e.mean, 0.1);
        assert_eq!(e.sd, Some(0.0));
        assert_eq!(e.half_width, Some(0.0));
        assert_eq!((e.lo, e.hi), (Some(0.1), Some(0.1)));
    }

    #[test]
    fn paired_differences_are_other_minus_baseline() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [1.5, 2.0, 3.5, 4.0];
        let d = paired_difference(&a, &b).unwrap();
        assert!(close(d.mean, 0.25, 1e-12));
        // The differences 0.5, 0, 0.5, 0 have sd √(0.25 / 3).
        let sd = (0.25f64 / 3.0).sqrt();
        assert!(close(d.sd.unwrap(), sd, 1e-12));
        // Identical samples differ by exactly 0.
        let same = paired_difference(&a, &a).unwrap();
        assert_eq!((same.mean, same.half_width), (0.0, Some(0.0)));
        assert_eq!(
            paired_difference(&a, &b[..3]),
            Err(StatsError::LengthMismatch {
                baseline: 4,
                other: 3
            })
        );
    }

    #[test]
    fn paired_differences_skip_seeds_missing_either_value() {
        let a = [Some(1.0), None, Some(3.0), Some(5.0)];
        let b = [Some(2.0), Some(9.0), None, Some(7.0)];
        let d = paired_difference_present(&a, &b).unwrap().unwrap();
        assert_eq!(d.n, 2);
        assert!(close(d.mean, 1.5, 1e-12));
        assert_eq!(paired_difference_present(&[None], &[Some(1.0)]), Ok(None));
        assert!(paired_difference_present(&a, &b[..1]).is_err());
    }
}
