//! Mean and spread of a figure over seeds.

use serde::{Deserialize, Serialize};

/// Per-seed values and their mean, sample standard deviation (n − 1), min and max. Every
/// statistic is `null` without values; `sd` also with a single value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Spread {
    /// Per paired seed, in seed order.
    pub per_seed: Vec<f64>,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Spread {
    pub fn of(values: Vec<f64>) -> Self {
        let n = values.len();
        if n == 0 {
            return Self::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = (n >= 2).then(|| {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        });
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            per_seed: values,
            mean: Some(mean),
            sd,
            min: Some(min),
            max: Some(max),
        }
    }

    /// Number of values.
    pub fn n(&self) -> usize {
        self.per_seed.len()
    }
}

/// Arithmetic mean, `None` without values.
pub fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Smallest of the present values, `None` if there is none.
pub fn min_present(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    values.flatten().reduce(f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_is_mean_and_sample_sd() {
        let s = Spread::of(vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.mean, Some(2.5));
        assert!((s.sd.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((s.min, s.max, s.n()), (Some(1.0), Some(4.0), 4));
        assert_eq!(Spread::of(vec![7.0]).sd, None);
        assert_eq!(Spread::of(vec![]), Spread::default());
        assert_eq!(mean([2.0, 4.0].into_iter()), Some(3.0));
        assert_eq!(mean(std::iter::empty()), None);
        assert_eq!(
            min_present([None, Some(3.0), Some(1.0)].into_iter()),
            Some(1.0)
        );
    }
}
