//! All traffic-model parameters in one place, with documented defaults and units.

use super::{IdmParams, MobilParams};

/// Parameters of the traffic model. `Default` gives the values used by the harness.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficParams {
    /// IDM parameters shared by all cars (T, s0, δ); `max_accel_mps2`/`comfortable_decel_mps2`
    /// are drawn per car from the ranges below, `desired_speed_mps` from the preset's spread.
    pub car_idm: IdmParams,
    /// Range [m/s²] of a car's maximum acceleration a. Default 1.0–1.5.
    pub car_max_accel_range_mps2: (f64, f64),
    /// Range [m/s²] of a car's comfortable deceleration b. Default 1.5–2.0.
    pub car_comfortable_decel_range_mps2: (f64, f64),
    /// IDM parameters of trucks (a = 1.0, b = 1.5, T = 1.5, s0 = 2, δ = 4; desired speed from
    /// the preset's truck cap).
    pub truck_idm: IdmParams,
    /// MOBIL parameters for cars (p = 0.2, a_thr = 0.2, b_safe = 4, bias 0.3).
    pub mobil: MobilParams,
    /// Trucks' keep-right bias [m/s²]. Default 0.6 (they keep right more strongly than cars).
    pub truck_keep_right_bias_mps2: f64,
    /// Highest lane index a truck may use. Default 1 (no trucks in the third lane and beyond).
    pub truck_max_lane: u8,
    /// Duration of a traffic lane change \[s\] (the vehicle occupies both lanes). Default 3.
    pub lane_change_duration_s: f64,
    /// Time after a completed lane change before the next decision \[s\]. Default 2.
    pub lane_change_cooldown_s: f64,
    /// Within this distance of a lane drop \[m\] the change out of the dropping lane is mandatory
    /// (safety criterion only), and no vehicle changes into such a lane. Default 300.
    pub mandatory_lane_change_distance_m: f64,
    /// Deceleration [m/s²] used to anticipate a lower speed limit ahead:
    /// v0_eff = min(v0, √(v0_next² + 2·b·d)). Default 1.0.
    pub anticipation_decel_mps2: f64,
    /// Lateral acceleration [m/s²] that caps speed in curves: v ≤ √(a_lat / |κ|). Default 2.0.
    pub lateral_accel_max_mps2: f64,
    /// Look-ahead time \[s\] for the curvature cap (the curve at s + v·t also counts). Default 2.
    pub curvature_preview_s: f64,
    /// A vehicle stops for a yellow light if that needs at most this deceleration [m/s²].
    /// Default 3.0.
    pub yellow_stop_decel_mps2: f64,
    /// … and for a red light if that needs at most this deceleration [m/s²]; otherwise it is
    /// too late to stop and it passes. Default 7.0.
    pub red_stop_decel_mps2: f64,
    /// A stopping vehicle's front comes to rest this far before the stop line \[m\]: the stop line
    /// is seen as a stopped leader whose rear is `stop_line_margin_m − s0` past the line.
    /// Default 1.0.
    pub stop_line_margin_m: f64,
    /// Physical braking limit [m/s²]: no vehicle decelerates harder. Default 9.0.
    pub max_decel_mps2: f64,
    /// Time constant \[s\] with which scripted vehicles track their scheduled speed. Default 1.0.
    pub scripted_speed_time_constant_s: f64,
    /// Initial population keeps this far clear behind the ego's start in its lane \[m\]. Default 60.
    pub ego_clearance_behind_m: f64,
    /// … and this far ahead of it in its lane \[m\]. Default 80.
    pub ego_clearance_ahead_m: f64,
    /// … and this far either side of it in the other lanes \[m\]. Default 20.
    pub ego_clearance_side_m: f64,
    /// Relative jitter of inflow and initial spacings (uniform in ±jitter × spacing).
    /// Default 0.3.
    pub spacing_jitter: f64,
}

impl Default for TrafficParams {
    fn default() -> Self {
        Self {
            car_idm: IdmParams::default(),
            car_max_accel_range_mps2: (1.0, 1.5),
            car_comfortable_decel_range_mps2: (1.5, 2.0),
            truck_idm: IdmParams {
                desired_speed_mps: 25.0,
                max_accel_mps2: 1.0,
                comfortable_decel_mps2: 1.5,
                ..IdmParams::default()
            },
            mobil: MobilParams::default(),
            truck_keep_right_bias_mps2: 0.6,
            truck_max_lane: 1,
            lane_change_duration_s: 3.0,
            lane_change_cooldown_s: 2.0,
            mandatory_lane_change_distance_m: 300.0,
            anticipation_decel_mps2: 1.0,
            lateral_accel_max_mps2: 2.0,
            curvature_preview_s: 2.0,
            yellow_stop_decel_mps2: 3.0,
            red_stop_decel_mps2: 7.0,
            stop_line_margin_m: 1.0,
            max_decel_mps2: 9.0,
            scripted_speed_time_constant_s: 1.0,
            ego_clearance_behind_m: 60.0,
            ego_clearance_ahead_m: 80.0,
            ego_clearance_side_m: 20.0,
            spacing_jitter: 0.3,
        }
    }
}
