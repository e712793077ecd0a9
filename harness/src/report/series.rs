//! Time series of one run read back from its MCAP file (`/ego/state`, `/ego/fmu`), decimated
//! for plotting.
//!
//! Decimation bins the 10 ms samples into intervals of `1 / sample_rate_hz`: positions, yaw and
//! cumulative fuel take the bin's last sample; the fuel rate takes the bin's mean, so that short
//! peaks still count towards the plotted area.

use std::path::Path;

use serde::Deserialize;

use crate::fmu::Signal;
use crate::sim::messages::{TOPIC_EGO_FMU, TOPIC_EGO_STATE};

/// A series of (time [s], value) points.
pub type Points = Vec<(f64, f64)>;

/// The plotted series of one run.
#[derive(Debug, Clone, Default)]
pub struct RunSeries {
    /// Front bumper along the route [m] over time.
    pub distance_m: Points,
    /// Heading relative to the road [°] over time.
    pub yaw_deg: Points,
    /// Cumulative fuel [g] over time (the FMU's fuel_mass, else the integral of fuel_rate).
    pub fuel_g: Points,
    /// Fuel rate [g/s] over time (bin means).
    pub fuel_rate_gps: Points,
    /// Whether `fuel_g` is the integral of fuel_rate because the FMU has no fuel_mass output.
    pub fuel_integrated: bool,
}

#[derive(Deserialize)]
struct StateMsg {
    time_s: f64,
    s_m: f64,
    yaw_rad: f64,
}

#[derive(Deserialize)]
struct FmuMsg {
    time_s: f64,
    signals: std::collections::BTreeMap<String, f64>,
}

/// Bins samples into intervals of `dt_s`.
#[derive(Debug)]
struct Decimator {
    dt_s: f64,
    bin: Option<i64>,
    last: (f64, f64),
    sum: f64,
    count: usize,
    mean: bool,
    out: Points,
}

impl Decimator {
    fn new(dt_s: f64, mean: bool) -> Self {
        Self {
            dt_s,
            bin: None,
            last: (0.0, 0.0),
            sum: 0.0,
            count: 0,
            mean,
            out: Vec::new(),
        }
    }

    fn push(&mut self, t: f64, v: f64) {
        if !(t.is_finite() && v.is_finite()) {
            return;
        }
        let bin = (t / self.dt_s).floor() as i64;
        if self.bin.is_some_and(|b| b != bin) {
            self.flush();
        }
        if self.bin.is_none() && !self.mean && self.out.is_empty() {
            // Keep the very first sample so that each curve starts at its initial value.
            self.out.push((t, v));
        }
        self.bin = Some(bin);
        self.last = (t, v);
        self.sum += v;
        self.count += 1;
    }

    fn flush(&mut self) {
        if self.count > 0 {
            let p = if self.mean {
                (self.last.0, self.sum / self.count as f64)
            } else {
                self.last
            };
            if self.out.last() != Some(&p) {
                self.out.push(p);
            }
        }
        self.bin = None;
        self.sum = 0.0;
        self.count = 0;
    }

    fn finish(mut self) -> Points {
        self.flush();
        self.out
    }
}

/// Reads and decimates the series of the MCAP file at `path` (`Err`: why it cannot be read).
pub fn read(path: &Path, sample_rate_hz: f64) -> Result<RunSeries, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let dt_s = 1.0 / sample_rate_hz.max(1e-3);
    let (mut dist, mut yaw) = (Decimator::new(dt_s, false), Decimator::new(dt_s, false));
    let (mut mass, mut rate) = (Decimator::new(dt_s, false), Decimator::new(dt_s, true));
    let mut integral = Decimator::new(dt_s, false);
    let mut integral_g = 0.0;
    let mut prev_rate: Option<(f64, f64)> = None;
    let (mut n_state, mut n_fmu, mut has_mass) = (0usize, 0usize, false);
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| format!("{}: not an MCAP file: {e}", path.display()))?;
    for msg in stream {
        let msg = msg.map_err(|e| format!("{}: {e}", path.display()))?;
        let topic = msg.channel.topic.as_str();
        if topic == TOPIC_EGO_STATE {
            let m: StateMsg = serde_json::from_slice(&msg.data)
                .map_err(|e| format!("{}: bad {topic} message: {e}", path.display()))?;
            dist.push(m.time_s, m.s_m);
            yaw.push(m.time_s, m.yaw_rad.to_degrees());
            n_state += 1;
        } else if topic == TOPIC_EGO_FMU {
            let m: FmuMsg = serde_json::from_slice(&msg.data)
                .map_err(|e| format!("{}: bad {topic} message: {e}", path.display()))?;
            if let Some(&r) = m.signals.get(Signal::FuelRate.name()) {
                rate.push(m.time_s, r);
                if let Some((t0, r0)) = prev_rate {
                    integral_g += 0.5 * (r + r0) * (m.time_s - t0);
                }
                prev_rate = Some((m.time_s, r));
                integral.push(m.time_s, integral_g);
            }
            if let Some(&g) = m.signals.get(Signal::FuelMass.name()) {
                mass.push(m.time_s, g);
                has_mass = true;
            }
            n_fmu += 1;
        }
    }
    if n_state == 0 {
        return Err(format!("{}: no {TOPIC_EGO_STATE} messages", path.display()));
    }
    if n_fmu == 0 {
        return Err(format!("{}: no {TOPIC_EGO_FMU} messages", path.display()));
    }
    Ok(RunSeries {
        distance_m: dist.finish(),
        yaw_deg: yaw.finish(),
        fuel_g: if has_mass {
            mass.finish()
        } else {
            integral.finish()
        },
        fuel_rate_gps: rate.finish(),
        fuel_integrated: !has_mass,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_first_and_last_sample_of_each_bin_or_its_mean() {
        let mut last = Decimator::new(0.1, false);
        let mut mean = Decimator::new(0.1, true);
        for i in 0..=20 {
            let t = i as f64 * 0.01;
            last.push(t, t * 10.0);
            mean.push(t, if i % 2 == 0 { 1.0 } else { 3.0 });
        }
        let last = last.finish();
        assert_eq!(last.first(), Some(&(0.0, 0.0)));
        assert_eq!(last.len(), 4, "{last:?}");
        assert!((last.last().unwrap().1 - 2.0).abs() < 1e-12);
        let mean = mean.finish();
        assert_eq!(mean.len(), 3, "{mean:?}");
        assert!((mean[0].1 - 2.0).abs() < 0.2);
    }
}
