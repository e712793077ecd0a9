//! A run's fuel, time and lane changes split by the kind of road segment the ego was on
//! (arterial, on-ramp, highway, off-ramp; `segments[].kind` of the map file), so that the
//! highway part of a map, the part the paper's lane selection is about, can be compared alone.
//!
//! Each FMU step's fuel and time go to the kind of the segment under the ego's front bumper at
//! the step's start; a completed lane change goes to the kind where it started. The four parts
//! add up to the run's totals (fuel up to floating-point rounding).

use multicruise_world::SegmentKind;
use serde::{Deserialize, Serialize};

/// Figures of one segment kind.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct KindFigures {
    /// Fuel burnt there [g].
    pub fuel_g: f64,
    /// Time spent there [s].
    pub time_s: f64,
    /// Completed lane changes that started there, discretionary and mandatory [–].
    pub discretionary_lane_changes: u32,
    pub mandatory_lane_changes: u32,
}

/// [`KindFigures`] per segment kind (summary.json `by_segment_kind`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BySegmentKind {
    pub arterial: KindFigures,
    pub on_ramp: KindFigures,
    pub highway: KindFigures,
    pub off_ramp: KindFigures,
}

impl BySegmentKind {
    /// The figures of `kind`.
    pub fn get(&self, kind: SegmentKind) -> &KindFigures {
        match kind {
            SegmentKind::Arterial => &self.arterial,
            SegmentKind::OnRamp => &self.on_ramp,
            SegmentKind::Highway => &self.highway,
            SegmentKind::OffRamp => &self.off_ramp,
        }
    }

    fn get_mut(&mut self, kind: SegmentKind) -> &mut KindFigures {
        match kind {
            SegmentKind::Arterial => &mut self.arterial,
            SegmentKind::OnRamp => &mut self.on_ramp,
            SegmentKind::Highway => &mut self.highway,
            SegmentKind::OffRamp => &mut self.off_ramp,
        }
    }

    /// One step of `h_s` [s] that burnt `fuel_g` [g] on a segment of `kind`.
    pub fn add_step(&mut self, kind: SegmentKind, fuel_g: f64, h_s: f64) {
        let k = self.get_mut(kind);
        k.fuel_g += fuel_g;
        k.time_s += h_s;
    }

    /// A completed lane change that started on a segment of `kind`.
    pub fn add_lane_change(&mut self, kind: SegmentKind, mandatory: bool) {
        let k = self.get_mut(kind);
        if mandatory {
            k.mandatory_lane_changes += 1;
        } else {
            k.discretionary_lane_changes += 1;
        }
    }

    /// The four kinds with their names, in the order arterial, on_ramp, highway, off_ramp.
    pub fn iter(&self) -> impl Iterator<Item = (SegmentKind, &KindFigures)> {
        [
            SegmentKind::Arterial,
            SegmentKind::OnRamp,
            SegmentKind::Highway,
            SegmentKind::OffRamp,
        ]
        .into_iter()
        .map(|k| (k, self.get(k)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_and_lane_changes_go_to_their_kind() {
        let mut b = BySegmentKind::default();
        b.add_step(SegmentKind::Arterial, 0.5, 0.01);
        b.add_step(SegmentKind::Highway, 1.5, 0.01);
        b.add_step(SegmentKind::Highway, 1.0, 0.02);
        b.add_lane_change(SegmentKind::Highway, false);
        b.add_lane_change(SegmentKind::OffRamp, true);
        assert_eq!(b.highway.fuel_g, 2.5);
        assert!((b.highway.time_s - 0.03).abs() < 1e-15);
        assert_eq!(b.arterial.fuel_g, 0.5);
        assert_eq!(b.on_ramp, KindFigures::default());
        assert_eq!(
            (
                b.highway.discretionary_lane_changes,
                b.highway.mandatory_lane_changes
            ),
            (1, 0)
        );
        assert_eq!(b.off_ramp.mandatory_lane_changes, 1);
        let total: f64 = b.iter().map(|(_, k)| k.fuel_g).sum();
        assert_eq!(total, 3.0);
        let json = serde_json::to_value(b).unwrap();
        assert_eq!(json["highway"]["fuel_g"], 2.5);
        assert_eq!(json["off_ramp"]["mandatory_lane_changes"], 1);
    }
}
