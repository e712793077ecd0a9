//! Speed traces (drive cycles): CSV `time_s,speed_mps`, linearly interpolated.

use std::path::{Path, PathBuf};

use super::error::CycleError;

/// The fastest speed a trace may ask for [m/s] (100 m/s = 360 km/h; the fastest EPA cycle,
/// US06, peaks at 35.9 m/s).
pub const MAX_TRACE_SPEED_MPS: f64 = 100.0;

/// A speed trace: strictly increasing times (s) and speeds (m/s, ≥ 0).
#[derive(Debug, Clone)]
pub struct SpeedTrace {
    pub path: PathBuf,
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
}

impl SpeedTrace {
    /// Reads a CSV with the header `time_s,speed_mps`.
    pub fn read(path: &Path) -> Result<Self, CycleError> {
        let text = std::fs::read_to_string(path).map_err(|source| CycleError::TraceIo {
            path: path.to_owned(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses CSV text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, CycleError> {
        let err = |line: u64, message: String| CycleError::Trace {
            path: path.to_owned(),
            line,
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let headers = rdr.headers().map_err(|e| err(1, e.to_string()))?.clone();
        if headers.iter().collect::<Vec<_>>() != ["time_s", "speed_mps"] {
            return Err(err(
                1,
                format!(
                    "header is {:?}, expected \"time_s,speed_mps\"",
                    headers.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        }
        let (mut time_s, mut speed_mps) = (Vec::new(), Vec::new());
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                err(line, e.to_string())
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            let num = |i: usize, what: &str| -> Result<f64, CycleError> {
                let s = rec.get(i).unwrap_or("");
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(line, format!("{what} {s:?} is not a finite number")))
            };
            let t = num(0, "time_s")?;
            let v = num(1, "speed_mps")?;
            if v < 0.0 {
                return Err(err(line, format!("speed_mps {v} is negative")));
            }
            if v > MAX_TRACE_SPEED_MPS {
                return Err(err(
                    line,
                    format!(
                        "speed_mps {v} is above {MAX_TRACE_SPEED_MPS} m/s ({} km/h), faster than any road vehicle's drive cycle; is the column in km/h?",
                        MAX_TRACE_SPEED_MPS * 3.6
                    ),
                ));
            }
            if let Some(&prev) = time_s.last()
                && t <= prev
            {
                return Err(err(
                    line,
                    format!("time_s {t} does not increase (previous {prev})"),
                ));
            }
            time_s.push(t);
            speed_mps.push(v);
        }
        if time_s.len() < 2 {
            return Err(err(1, "a trace needs at least two rows".into()));
        }
        Ok(Self {
            path: path.to_owned(),
            time_s,
            speed_mps,
        })
    }

    pub fn start_s(&self) -> f64 {
        self.time_s[0]
    }

    pub fn end_s(&self) -> f64 {
        *self.time_s.last().expect("at least two rows")
    }

    /// The speed at `t` (m/s), linearly interpolated, held constant outside the trace.
    pub fn speed(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.time_s, &self.speed_mps);
        if t <= ts[0] {
            return vs[0];
        }
        if t >= self.end_s() {
            return *vs.last().expect("non-empty");
        }
        let i = ts.partition_point(|&x| x <= t); // ts[i-1] <= t < ts[i]
        let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// Central-difference slope of the interpolated trace at `t` (m/s²), half-width `half_s`.
    pub fn slope(&self, t: f64, half_s: f64) -> f64 {
        (self.speed(t + half_s) - self.speed(t - half_s)) / (2.0 * half_s)
    }

    /// Minimum and maximum of the interpolated speed over [t − w, t + w] (m/s).
    pub fn window_extrema(&self, t: f64, w: f64) -> (f64, f64) {
        let (a, b) = (t - w, t + w);
        let (mut lo, mut hi) = {
            let (va, vb) = (self.speed(a), self.speed(b));
            (va.min(vb), va.max(vb))
        };
        let start = self.time_s.partition_point(|&x| x <= a);
        for i in start..self.time_s.len() {
            if self.time_s[i] >= b {
                break;
            }
            lo = lo.min(self.speed_mps[i]);
            hi = hi.max(self.speed_mps[i]);
        }
        (lo, hi)
    }

    /// First time the trace moves (speed > 0), s.
    pub fn first_motion_s(&self) -> Option<f64> {
        self.speed_mps
            .iter()
            .position(|&v| v > 0.0)
            .map(|i| self.time_s[i])
    }

    /// Distance of the trace itself (trapezoidal), m.
    pub fn distance_m(&self) -> f64 {
        self.time_s
            .windows(2)
            .zip(self.speed_mps.windows(2))
            .map(|(t, v)| 0.5 * (v[0] + v[1]) * (t[1] - t[0]))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace() -> SpeedTrace {
        SpeedTrace::parse("time_s,speed_mps\n0,0\n1,0\n3,4\n4,2\n", Path::new("t.csv")).unwrap()
    }

    #[test]
    fn interpolates_and_differentiates() {
        let t = trace();
        assert_eq!(t.speed(2.0), 2.0);
        assert_eq!(t.speed(10.0), 2.0);
        assert!((t.slope(2.0, 0.01) - 2.0).abs() < 1e-12);
        assert_eq!(t.window_extrema(3.0, 1.0), (2.0, 4.0));
        assert_eq!(t.distance_m(), 4.0 + 3.0);
        assert_eq!(t.first_motion_s(), Some(3.0));
    }

    #[test]
    fn bad_rows_are_located() {
        let e = SpeedTrace::parse("time_s,speed_mps\n0,0\n0,1\n", Path::new("t.csv")).unwrap_err();
        assert!(
            e.to_string().contains("line 3") && e.to_string().contains("does not increase"),
            "{e}"
        );
        let e =
            SpeedTrace::parse("time_s,speed_mps\n0,0\n1,1e9\n", Path::new("t.csv")).unwrap_err();
        assert!(
            e.to_string().contains("line 3") && e.to_string().contains("above 100 m/s"),
            "{e}"
        );
        let e = SpeedTrace::parse("t,v\n0,0\n", Path::new("t.csv")).unwrap_err();
        assert!(
            e.to_string().contains("expected \"time_s,speed_mps\""),
            "{e}"
        );
    }
}
