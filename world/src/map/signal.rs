//! Fixed-time signal plans.

use serde::Serialize;

/// The state a signal head shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalState {
    /// Go.
    Green,
    /// Stop if you can do so comfortably.
    Yellow,
    /// Stop.
    Red,
}

/// A fixed-time plan: green, then yellow, then red (the rest of the cycle), repeating; the cycle
/// starts (green onset) at `offset_s` and every `cycle_s` after it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignalPlan {
    /// Cycle length \[s\].
    pub cycle_s: f64,
    /// Green time per cycle \[s\].
    pub green_s: f64,
    /// Yellow time per cycle \[s\], after green.
    pub yellow_s: f64,
    /// Time of a green onset \[s\] (0 ≤ offset < cycle).
    pub offset_s: f64,
}

impl SignalPlan {
    /// Red time per cycle \[s\].
    pub fn red_s(&self) -> f64 {
        self.cycle_s - self.green_s - self.yellow_s
    }

    /// State at simulation time `t_s` and the time until it next changes \[s\].
    pub fn state_at(&self, t_s: f64) -> (SignalState, f64) {
        let phase = (t_s - self.offset_s).rem_euclid(self.cycle_s);
        if phase < self.green_s {
            (SignalState::Green, self.green_s - phase)
        } else if phase < self.green_s + self.yellow_s {
            (SignalState::Yellow, self.green_s + self.yellow_s - phase)
        } else {
            (SignalState::Red, self.cycle_s - phase)
        }
    }
}

/// A signalised stop line on the route.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Signal {
    /// Index in the map's signal list (ordered by position).
    pub id: usize,
    /// Name from the map file, or `segment\[i\].signal\[j\]`.
    pub name: String,
    /// Stop-line position along the route \[m\].
    pub stop_line_m: f64,
    /// Index of the segment it belongs to.
    pub segment: usize,
    /// The fixed-time plan.
    pub plan: SignalPlan,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_follow_offset_and_cycle() {
        let p = SignalPlan {
            cycle_s: 60.0,
            green_s: 30.0,
            yellow_s: 4.0,
            offset_s: 10.0,
        };
        assert_eq!(p.state_at(10.0), (SignalState::Green, 30.0));
        assert_eq!(p.state_at(41.0).0, SignalState::Yellow);
        let (st, ttc) = p.state_at(45.0);
        assert_eq!(st, SignalState::Red);
        assert!((ttc - 25.0).abs() < 1e-9);
        // before the offset: the previous cycle, red until t = 10
        assert_eq!(p.state_at(5.0), (SignalState::Red, 5.0));
        assert!((p.red_s() - 26.0).abs() < 1e-12);
    }
}
