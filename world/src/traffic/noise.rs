//! Driver noise (opt-in, per preset): a seeded acceleration perturbation added to each
//! background driver's car-following acceleration, which makes traffic that is string-stable
//! without it oscillate, with waves that grow upstream.
//!
//! The perturbation ε of each driver is an Ornstein–Uhlenbeck process (a Wiener process with
//! exponential decay), in the discrete form the Human Driver Model uses for its estimation errors
//! (Treiber, Kesting & Helbing, "Delays, inaccuracies and anticipation in microscopic traffic
//! models", Physica A 360, 2006, eq. 9), here scaled to an acceleration as the external
//! acceleration noise of Treiber & Kesting, "The Intelligent Driver Model with stochasticity —
//! new insights into traffic flow oscillations", Transp. Res. B 117, 2018 (arXiv:1708.06952):
//!
//! ```text
//! ε(t + Δt) = e^(−Δt/τ) · ε(t) + σ · √(1 − e^(−2Δt/τ)) · ξ,    ξ ~ N(0, 1) per driver and step
//! a = a_IDM + ε                                                (then the braking limit applies)
//! ```
//! Stationary: mean 0, standard deviation σ, correlation time τ, for any step Δt (exact
//! discretisation). Lane-change decisions (MOBIL) use the noise-free accelerations.

/// Parameters of the driver noise. `Default` gives the values of the `stop_and_go` preset.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriverNoiseParams {
    /// Stationary standard deviation σ of the acceleration perturbation [m/s²]. Default 0.3
    /// (synthetic: small against the IDM's a = 1.0–1.5 m/s², the order of the noise intensities
    /// Treiber & Kesting 2018 use).
    pub accel_sd_mps2: f64,
    /// Correlation time τ \[s\]. Default 5 (synthetic: a driver's "drift" lasts a few seconds;
    /// the HDM's estimation errors use τ̃ = 20 s).
    pub correlation_time_s: f64,
}

impl Default for DriverNoiseParams {
    fn default() -> Self {
        Self {
            accel_sd_mps2: 0.3,
            correlation_time_s: 5.0,
        }
    }
}

/// Decay factor `e^(−Δt/τ)` of one step.
pub fn decay(dt_s: f64, correlation_time_s: f64) -> f64 {
    (-dt_s / correlation_time_s).exp()
}

/// One exact step of the Ornstein–Uhlenbeck perturbation: from `eps_mps2` with a standard
/// normal draw `xi` [m/s²].
pub fn ou_step(p: &DriverNoiseParams, eps_mps2: f64, dt_s: f64, xi: f64) -> f64 {
    let r = decay(dt_s, p.correlation_time_s);
    r * eps_mps2 + p.accel_sd_mps2 * (1.0 - r * r).sqrt() * xi
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rng;

    #[test]
    fn stationary_sd_and_correlation_time_are_the_parameters() {
        let p = DriverNoiseParams::default();
        let mut r = Rng::seed_from_u64(3);
        let dt = 0.1;
        let (mut x, mut sum2, mut lag, n) = (0.0, 0.0, 0.0, 400_000);
        let k = (p.correlation_time_s / dt) as usize;
        let mut hist = std::collections::VecDeque::new();
        for i in 0..n {
            x = ou_step(&p, x, dt, r.standard_normal());
            let old = if hist.len() == k {
                hist.pop_front()
            } else {
                None
            };
            if i > 1000 {
                sum2 += x * x;
                lag += x * old.unwrap_or(0.0);
            }
            hist.push_back(x);
        }
        let m = (n - 1001) as f64;
        let sd = (sum2 / m).sqrt();
        assert!(
            (sd - p.accel_sd_mps2).abs() < 0.05 * p.accel_sd_mps2,
            "sd {sd}"
        );
        // autocorrelation at lag τ is 1/e
        let rho = lag / m / (sd * sd);
        assert!((rho - (-1.0f64).exp()).abs() < 0.08, "rho(τ) = {rho}");
    }
}
