//! Per-vehicle longitudinal model: desired speed (limit, anticipation, curvature), obstacles
//! (lane ends, signals), IDM or scripted acceleration.

use super::World;
use crate::map::{LaneEnd, LaneInterval, Map, Segment, SignalState, VehicleKind};
use crate::traffic::{Vehicle, idm, power};

/// A leader as the car-following model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lead {
    /// Bumper-to-bumper gap \[m\].
    pub gap_m: f64,
    /// Leader speed [m/s].
    pub v_mps: f64,
}

/// Beyond this distance \[m\] lane ends and signals are not looked at.
const OBSTACLE_LOOKAHEAD_M: f64 = 250.0;

impl World {
    /// Desired speed [m/s] of `v` at `s`: its factor × the limit, anticipating a lower limit in
    /// the next segment, capped in curves and by the vehicle's own top speed.
    /// Always inlined (see [`Self::follow_accel`]): once per vehicle and step.
    #[inline(always)]
    pub(crate) fn desired_speed(&self, v: &Vehicle, s: f64) -> f64 {
        self.desired_speed_in(v, s, self.route.segment_index_at(s))
    }

    /// [`Self::desired_speed`] with `k` the index of the segment containing `s`
    /// (`RouteIndex::segment_index_at(s)`, found by the caller). Always inlined, as it.
    #[inline(always)]
    pub(crate) fn desired_speed_in(&self, v: &Vehicle, s: f64, k: usize) -> f64 {
        let p = &self.params;
        let row = &self.segment_speeds[k];
        let mut v0 = v.desired_speed_factor * row.limit_mps;
        // After the last segment `next_limit_mps` is NaN: the test is false, as with no next.
        let v0n = v.desired_speed_factor * row.next_limit_mps;
        if v0n < v0 {
            let d = (row.end_m - s).max(0.0);
            v0 = v0.min((v0n * v0n + 2.0 * p.anticipation_decel_mps2 * d).sqrt());
        }
        // No curve of the segment can lower v0 (see `curve_free_speed_mps`): the lookups below
        // would leave it as it is.
        if v0 <= row.curve_free_mps {
            return v0.min(v.max_speed_mps);
        }
        let seg = &self.map.segments[k];
        let local = s - seg.start_m;
        let ahead = (local + v.v_mps * p.curvature_preview_s).min(seg.length_m());
        let kappa = seg
            .curvature_1pm
            .at(local)
            .abs()
            .max(seg.curvature_1pm.at(ahead).abs());
        if kappa > 1e-9 {
            v0 = v0.min((p.lateral_accel_max_mps2 / kappa).sqrt());
        }
        v0.min(v.max_speed_mps)
    }

    /// The end of a lane ahead of `v` as a stopped leader, if the lane drops within look-ahead.
    /// `here`: the lane's stretch at `v` (`Map::lane_interval_at(lane, v.s_m)`), found by the
    /// caller.
    pub(crate) fn lane_end_obstacle(
        &self,
        v: &Vehicle,
        here: Option<&LaneInterval>,
    ) -> Option<Lead> {
        let iv = here?;
        let d = iv.end_m - v.s_m;
        (iv.end == LaneEnd::Drop && d < OBSTACLE_LOOKAHEAD_M).then_some(Lead {
            gap_m: d + v.idm.min_gap_m - self.params.stop_line_margin_m,
            v_mps: 0.0,
        })
    }

    /// The next stop line as a stopped leader, if its signal shows yellow or red and `v` can still
    /// stop with the allowed deceleration.
    pub(crate) fn signal_obstacle(&self, v: &Vehicle) -> Option<Lead> {
        self.signal_obstacle_with(v, None)
    }

    /// [`Self::signal_obstacle`] with every signal's state now given by index in `Map::signals`
    /// (`None`: each from its plan; the same states, found once per step instead of once per
    /// vehicle, by [`signal_states`]).
    /// Always inlined (see [`Self::follow_accel`]): once per vehicle and step.
    #[inline(always)]
    pub(crate) fn signal_obstacle_with(
        &self,
        v: &Vehicle,
        states: Option<&[SignalState]>,
    ) -> Option<Lead> {
        let next = self.route.next_signal(&self.map, v.s_m);
        self.signal_obstacle_of(v, next.map(|(i, g)| (i, g.stop_line_m)), states)
    }

    /// [`Self::signal_obstacle_with`] with `next` the index in `Map::signals` of the next
    /// signal ahead of `v` and its stop line \[m\] (`RouteIndex::next_signal(map, v.s_m)`,
    /// found by the caller). Always inlined, as it.
    #[inline(always)]
    pub(crate) fn signal_obstacle_of(
        &self,
        v: &Vehicle,
        next: Option<(usize, f64)>,
        states: Option<&[SignalState]>,
    ) -> Option<Lead> {
        let (i, stop_line_m) = next?;
        let d = stop_line_m - v.s_m;
        if d > OBSTACLE_LOOKAHEAD_M {
            return None;
        }
        let state = match states {
            Some(states) => states[i],
            None => self.map.signals[i].plan.state_at(self.t_s).0,
        };
        let limit = match state {
            SignalState::Green => return None,
            SignalState::Yellow => self.params.yellow_stop_decel_mps2,
            SignalState::Red => self.params.red_stop_decel_mps2,
        };
        let margin = self.params.stop_line_margin_m;
        let needed = v.v_mps * v.v_mps / (2.0 * (d - margin).max(0.01));
        (needed <= limit).then_some(Lead {
            gap_m: d + v.idm.min_gap_m - margin,
            v_mps: 0.0,
        })
    }

    /// Acceleration of `v` behind `lead` alone (no obstacles) with desired speed `v0` [m/s²].
    /// Always inlined: called up to four times per vehicle and step, and the call itself (about
    /// 15 instructions of saving and restoring registers) was 2 % of the step (callgrind,
    /// `benches/step.rs`).
    #[inline(always)]
    pub(crate) fn follow_accel(&self, v: &Vehicle, v0: f64, lead: Option<Lead>) -> f64 {
        let a = match v.scripted {
            Some(i) => {
                let free = match self.scripts[i].cmd_mps2 {
                    Some(a) => a,
                    None => {
                        let target = self.scripted_target_mps(i, self.t_s);
                        ((target - v.v_mps) / self.params.scripted_speed_time_constant_s)
                            .clamp(-v.idm.comfortable_decel_mps2, v.idm.max_accel_mps2)
                    }
                };
                match lead {
                    Some(l) => free.min(idm::interaction_acceleration(
                        &v.idm,
                        v.v_mps,
                        l.gap_m,
                        v.v_mps - l.v_mps,
                    )),
                    None => free,
                }
            }
            None => {
                let a = idm::acceleration_with_scale(
                    &v.idm,
                    v.idm_braking_scale_mps2,
                    v.v_mps,
                    v0,
                    lead.map(|l| (l.gap_m, v.v_mps - l.v_mps)),
                );
                match self.preset.truck_power {
                    Some(tp) if v.kind == VehicleKind::Truck => {
                        let grade = self.map.road_at(v.s_m).grade_rad;
                        a.min(power::max_accel_mps2(&tp, v.v_mps, grade))
                    }
                    _ => a,
                }
            }
        };
        a.max(-self.params.max_decel_mps2)
    }

    /// Desired speed [m/s] of `v` in `lane`: `v0` capped by the lane slowdowns in force there or
    /// ahead within look-ahead (`crate::map::LaneSlowdown`); `v0` itself on maps without any.
    pub(crate) fn lane_desired_speed(&self, v: &Vehicle, v0: f64, lane: u8) -> f64 {
        let mut v0 = v0;
        for z in &self.map.lane_slowdowns {
            if z.lane != lane || !z.is_active(self.t_s) || v.s_m > z.to_m {
                continue;
            }
            let d = z.from_m - v.s_m;
            if d < OBSTACLE_LOOKAHEAD_M {
                let cap = crate::map::anticipated_cap_mps(
                    z.speed_limit_mps,
                    d,
                    self.params.anticipation_decel_mps2,
                );
                v0 = v0.min(cap);
            }
        }
        v0
    }

    /// Acceleration of `v` in `lane` behind `lead`, including that lane's end and the signals.
    pub(crate) fn accel_in_lane(&self, v: &Vehicle, v0: f64, lane: u8, lead: Option<Lead>) -> f64 {
        let here = self.map.lane_interval_at(lane, v.s_m);
        self.accel_in_lane_with_signal(v, v0, lane, here, lead, self.signal_obstacle(v))
    }

    /// [`Self::accel_in_lane`] with the signal obstacle `signal` already found
    /// ([`Self::signal_obstacle`] of `v` now: it does not depend on the lane) and the lane's
    /// stretch at `v` (`here`: `Map::lane_interval_at(lane, v.s_m)`). Always inlined (into
    /// the acceleration sweep of the step, once per vehicle and lane): with the decisions'
    /// functions as they are now, that costs fewer instructions than the call (callgrind).
    #[inline(always)]
    pub(crate) fn accel_in_lane_with_signal(
        &self,
        v: &Vehicle,
        v0: f64,
        lane: u8,
        here: Option<&LaneInterval>,
        lead: Option<Lead>,
        signal: Option<Lead>,
    ) -> f64 {
        let v0 = self.lane_v0(v, v0, lane);
        let a = self.follow_accel(v, v0, lead);
        self.with_obstacles(v, v0, here, signal, a)
    }

    /// The first half of [`Self::accel_in_lane_with_signal`]: the desired speed in `lane`
    /// ([`Self::lane_v0`]) and the acceleration behind `lead` alone, an upper bound of the
    /// whole (see [`Self::with_obstacles`]). Always inlined: with the two directions of a
    /// decision written out (`World::choose_lane_change_with`), the inlined IDM costs fewer
    /// instructions than the call (callgrind; out of line it did in the loop over directions).
    #[inline(always)]
    pub(crate) fn accel_behind_leader(
        &self,
        v: &Vehicle,
        v0: f64,
        lane: u8,
        lead: Option<Lead>,
    ) -> (f64, f64) {
        let v0 = self.lane_v0(v, v0, lane);
        (v0, self.follow_accel(v, v0, lead))
    }

    /// [`Self::lane_desired_speed`], or `v0` itself without a lookup on maps without lane
    /// slowdowns: the desired speed that [`Self::accel_in_lane_with_signal`] uses in `lane`.
    #[inline(always)]
    pub(crate) fn lane_v0(&self, v: &Vehicle, v0: f64, lane: u8) -> f64 {
        if self.map.lane_slowdowns.is_empty() {
            v0
        } else {
            self.lane_desired_speed(v, v0, lane)
        }
    }

    /// The second half of [`Self::accel_in_lane_with_signal`]: `a_lead` (the acceleration
    /// behind the leader, `follow_accel(v, v0, lead)` with `v0` from [`Self::lane_v0`]) lowered
    /// by the lane's end and the signal as obstacles, in that order. The result is never above
    /// `a_lead` unless `a_lead` is NaN (`f64::min` with a non-NaN operand is at most it).
    #[inline(always)]
    pub(crate) fn with_obstacles(
        &self,
        v: &Vehicle,
        v0: f64,
        here: Option<&LaneInterval>,
        signal: Option<Lead>,
        a_lead: f64,
    ) -> f64 {
        let mut a = a_lead;
        if let Some(o) = self.lane_end_obstacle(v, here) {
            a = a.min(self.follow_accel(v, v0, Some(o)));
        }
        if let Some(o) = signal {
            a = a.min(self.follow_accel(v, v0, Some(o)));
        }
        a
    }
}

/// What [`World::desired_speed`] reads of one segment, side by side (`World::segment_speeds`,
/// by segment index): one lookup instead of three in the once-per-vehicle pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SegmentSpeeds {
    /// The segment's speed limit [m/s].
    limit_mps: f64,
    /// The next segment's speed limit [m/s]; NaN for the last segment (no next).
    next_limit_mps: f64,
    /// The segment's end \[m\].
    end_m: f64,
    /// [`curve_free_speed_mps`] of the segment [m/s].
    curve_free_mps: f64,
}

/// Every segment's [`SegmentSpeeds`] of `map`, in route order.
pub(super) fn segment_speeds(map: &Map, lateral_accel_max_mps2: f64) -> Vec<SegmentSpeeds> {
    let segs = &map.segments;
    segs.iter()
        .enumerate()
        .map(|(k, seg)| SegmentSpeeds {
            limit_mps: seg.speed_limit_mps,
            next_limit_mps: segs.get(k + 1).map_or(f64::NAN, |n| n.speed_limit_mps),
            end_m: seg.end_m,
            curve_free_mps: curve_free_speed_mps(seg, lateral_accel_max_mps2),
        })
        .collect()
}

/// The state of every signal of `map` at `t_s` \[s\], in the order of `Map::signals`.
pub(super) fn signal_states(map: &Map, t_s: f64, out: &mut Vec<SignalState>) {
    out.clear();
    out.extend(map.signals.iter().map(|g| g.plan.state_at(t_s).0));
}

/// Relative margin by which a segment's largest |κ| is raised in [`curve_free_speed_mps`]: far
/// above the rounding of a profile's interpolation (a few ulps), so the raised value bounds
/// every |κ| that `Profile::at` can return on the segment.
const CURVATURE_BOUND_MARGIN: f64 = 1e-6;

/// The desired speed [m/s] up to which no curve of `seg` lowers a vehicle's desired speed:
/// √(a_lat / κ_b), κ_b the largest |κ| over the segment's curvature breakpoints (a
/// piecewise-linear profile is largest at one of them) raised by [`CURVATURE_BOUND_MARGIN`];
/// infinite on a straight segment. For v0 ≤ this, `v0.min(√(a_lat / κ))` is v0 at every κ of
/// the segment (division and square root round monotonically), so the lookups can be skipped
/// without changing a bit.
pub(super) fn curve_free_speed_mps(seg: &Segment, lateral_accel_max_mps2: f64) -> f64 {
    let kappa_max_1pm = seg
        .curvature_1pm
        .points()
        .map(|(_, k)| k.abs())
        .fold(0.0, f64::max); // finite: curvatures are range-checked on load
    if kappa_max_1pm == 0.0 {
        return f64::INFINITY;
    }
    (lateral_accel_max_mps2 / (kappa_max_1pm * (1.0 + CURVATURE_BOUND_MARGIN))).sqrt()
}

#[cfg(test)]
mod tests {
    use super::curve_free_speed_mps;
    use crate::map::Map;

    /// The skip in `World::desired_speed` is exact only if no |κ| that `Profile::at` returns on
    /// a segment caps a desired speed at or below `curve_free_speed_mps`: checked on every
    /// segment of the shipped maps and of a map with sign changes and sharp curves, on a 0.25 m
    /// grid and next to every breakpoint.
    #[test]
    fn no_curvature_on_a_segment_caps_below_its_curve_free_speed() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../maps");
        let mut maps: Vec<Map> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .filter(|p| p.file_name().is_some_and(|n| n != "traffic.toml"))
            .map(|p| Map::load(&p).unwrap())
            .collect();
        let curvy = "name = \"curvy\"\n[ego]\nstart_s_m = 0\n[[segment]]\nkind = \"highway\"\n\
            length_m = 900\nlanes = 2\nspeed_limit_kmh = 100\ncurvature = [\n\
            { s_m = 0, curvature_1pm = 0.0 },\n{ s_m = 133.3, curvature_1pm = 0.0123 },\n\
            { s_m = 400.1, curvature_1pm = -0.0311 },\n{ s_m = 401, curvature_1pm = 0.0007 },\n\
            { s_m = 900, curvature_1pm = -0.0004 },\n]\n";
        maps.push(Map::from_toml_str(curvy, "curvy.toml").unwrap());
        let a_lat = crate::traffic::TrafficParams::default().lateral_accel_max_mps2;
        let mut checked = 0;
        for map in &maps {
            for seg in &map.segments {
                let cap = curve_free_speed_mps(seg, a_lat);
                let mut at: Vec<f64> = (0..=(seg.length_m() * 4.0) as usize)
                    .map(|k| k as f64 * 0.25)
                    .collect();
                for (s, _) in seg.curvature_1pm.points() {
                    at.extend([s.next_down(), s, s.next_up()]);
                }
                for local in at {
                    let kappa = seg.curvature_1pm.at(local).abs();
                    if kappa > 1e-9 {
                        assert!(
                            (a_lat / kappa).sqrt() >= cap,
                            "{} {}: κ {kappa} at {local} m caps below {cap}",
                            map.name,
                            seg.name
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 10_000, "{checked}");
    }
}
