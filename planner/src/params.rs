//! Every tunable of the planner, in one struct with documented units and defaults
//! (in the manner of rapier's `IntegrationParameters`).
//!
//! The paper (Aoki et al., MultiCruise, Sec. IV) names the penalty scale `s`, the cost threshold
//! `C_Thr` and the navigation threshold `D_Thr` but gives no values; the defaults chosen here, and
//! why, are in the field docs. Costs are in grams of fuel equivalent (`g`), since the cruise cost
//! Γ is fuel-weighted (`w_f = 1 /g`).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Standard gravity [m/s²], used for grade as equivalent acceleration `g·sin θ`.
pub const GRAVITY_MPS2: f64 = 9.806_65;

/// All planner parameters. `PlannerParams::default()` is the configuration the project runs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerParams {
    /// Planning horizon and sampling.
    pub horizon: HorizonParams,
    /// Candidate speed-trajectory families (Werling et al., ICRA 2010).
    pub candidates: CandidateParams,
    /// Dynamic and comfort limits every candidate must respect.
    pub limits: LimitParams,
    /// Car-following spacing policy `s0 + τ·v`.
    pub following: FollowingParams,
    /// Weights of the cruise cost Γ.
    pub cost: CostParams,
    /// Eco-Lane Selection (Algorithm 1 of the paper) and the lane-change penalty.
    pub lane_selection: LaneSelectionParams,
    /// Space checker for lane changes.
    pub space_checker: SpaceCheckerParams,
    /// Lane-change manoeuvre timing.
    pub lane_change: LaneChangeParams,
    /// Emergency fallback when no candidate is feasible.
    pub fallback: FallbackParams,
    /// Blocked mandatory lane changes: slow down to open a gap, stop before the deadline.
    pub mandatory: MandatoryParams,
    /// Adaptive cruise control of the ACC protocols (validated by [`crate::acc::AccParams::validate`]).
    pub acc: crate::acc::AccParams,
}

/// Horizon over which candidates are compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HorizonParams {
    /// Common horizon `H` [s], default 10 s. Every candidate is held at its terminal speed out to
    /// `H` so that costs compare like with like across candidates and lanes.
    pub horizon_s: f64,
    /// Sampling step `Δt` [s] of feasibility checks and cost sums, default 0.1 s.
    pub sample_dt_s: f64,
    /// Time into the chosen trajectory [s] whose acceleration is commanded, default 0.1 s (one
    /// planner period: the command is held until the next tick).
    pub command_lookahead_s: f64,
    /// Spacing [m] at which the road preview is resampled once per tick for the candidate
    /// checks, default 1 m (a speed-limit step is then ramped over at most 1 m).
    pub road_sample_spacing_m: f64,
}

impl Default for HorizonParams {
    fn default() -> Self {
        Self {
            horizon_s: 10.0,
            sample_dt_s: 0.1,
            command_lookahead_s: 0.1,
            road_sample_spacing_m: 1.0,
        }
    }
}

/// Candidate families.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CandidateParams {
    /// Manoeuvre durations `T` [s], default {4, 5, …, 10} s.
    pub durations_s: Vec<f64>,
    /// Terminal-speed grid step of the velocity-keeping family [m/s], default 0.5 m/s (the grid
    /// runs from 0 to the speed cap; the cap itself is always a grid point).
    pub speed_step_mps: f64,
    /// Offsets `δ` [m] of the following family's terminal position around the desired gap,
    /// default {−5, 0, +5} m.
    pub following_offsets_m: Vec<f64>,
}

impl Default for CandidateParams {
    fn default() -> Self {
        Self {
            durations_s: vec![4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0],
            speed_step_mps: 0.5,
            following_offsets_m: vec![-5.0, 0.0, 5.0],
        }
    }
}

/// Dynamic limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LimitParams {
    /// Lowest planned acceleration `a_min` [m/s²], default −3 m/s² (a firm but non-emergency
    /// brake; ISO 15622 allows ACC up to 3.5 m/s² at highway speed).
    pub accel_min_mps2: f64,
    /// Highest planned acceleration `a_max` [m/s²], default 2 m/s² (within what a 150 kW
    /// midsize sedan delivers up to highway speed).
    pub accel_max_mps2: f64,
    /// Jerk bound `|j| ≤ j_max` [m/s³], default 3 m/s³ (between ISO 15622's 2.5 m/s³ comfort
    /// figure and what a braking lead demands of a follower at `τ` = 1.5 s).
    pub jerk_max_mps3: f64,
    /// Lateral-acceleration bound in curves `a_lat,max` [m/s²], default 2 m/s²; the speed cap
    /// is `min(limit, sqrt(a_lat,max / |κ|))`.
    pub lateral_accel_max_mps2: f64,
}

impl Default for LimitParams {
    fn default() -> Self {
        Self {
            accel_min_mps2: -3.0,
            accel_max_mps2: 2.0,
            jerk_max_mps3: 3.0,
            lateral_accel_max_mps2: 2.0,
        }
    }
}

/// Constant-time-headway spacing policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FollowingParams {
    /// Standstill gap `s0` [m], default 2 m (IDM's value; also the stop-line clearance).
    pub standstill_gap_m: f64,
    /// Time headway `τ` [s], default 1.5 s (IDM's `T`, the common ACC setting).
    pub time_headway_s: f64,
    /// Deceleration `b_stop` [m/s²] (positive) of the stop-line spacing `s0 + v²/(2·b_stop)`,
    /// default 2 m/s²: the ego can always still stop gently before a red stop line (a
    /// 50 km/h approach starts braking ≥ 50 m before it), which also favours the long,
    /// fuel-cut coasting of an eco-approach.
    pub stop_line_decel_mps2: f64,
}

impl Default for FollowingParams {
    fn default() -> Self {
        Self {
            standstill_gap_m: 2.0,
            time_headway_s: 1.5,
            stop_line_decel_mps2: 2.0,
        }
    }
}

/// Weights of Γ = w_f·fuel + w_p·progress shortfall + w_c·Σ j²Δt + terminal cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CostParams {
    /// Fuel weight `w_f` [1/g], default 1 /g: Γ is counted in grams of fuel equivalent.
    pub fuel_weight_per_g: f64,
    /// Progress factor `k_p` [-], default 3: the progress weight is
    /// `w_p = k_p · F(v_lim, 0) / v_lim` [g/m], i.e. a metre of progress lost against driving
    /// at the cap costs `k_p` times the fuel needed to cruise it.
    ///
    /// Why not 1 (the first proposal of docs/design.md §5): with `k_p = 1`, Γ prices lost progress at
    /// exactly the cruise fuel per metre, so for any vehicle whose fuel per metre rises with
    /// speed (every car above ~60 km/h, aerodynamics) following a slow lead is *always* cheaper
    /// than overtaking it, and the planner would sit behind a 70 km/h truck on a 112 km/h road
    /// forever — the opposite of the paper's simple scenario. The progress term must carry the
    /// value of time. `k_p = 3` prices a second lost at ≈3× the cruise fuel rate
    /// (≈4 g/s at 112 km/h for the reference sedan, ≈5.7 mL/s of gasoline), which at ~1 $/L is
    /// ≈20 $/h, the order of the US DOT's value of personal travel time.
    pub progress_factor: f64,
    /// Comfort weight `w_c` [g·s⁵/m²] on Σ j²·Δt, default 0.1.
    pub comfort_weight: f64,
    /// Reference acceleration `a_r` [m/s²] of the terminal cost, default 1 m/s²; 0 disables
    /// the terminal cost.
    ///
    /// A candidate that ends the horizon below the cap leaves a speed deficit that a finite
    /// horizon does not see: without a terminal cost, slowing down always looks cheap (the fuel
    /// saved is inside the horizon, the cost of speeding up again outside it), and the planner
    /// drifts below the limit on a free road and undervalues leaving a slow lane. The terminal
    /// cost prices restoring the cap `v_ref` from the terminal speed `v_T` at `a_r`: the extra
    /// fuel `(F(v̄, a_r) − F(v̄, 0))·(v_ref − v_T)/a_r` at `v̄ = (v_T + v_ref)/2` (read from the
    /// same fuel table, so it is this vehicle's), plus the progress lost meanwhile,
    /// `w_p·(v_ref − v_T)²/(2·a_r)`. 1 m/s² is a typical eco-driving acceleration.
    pub terminal_reaccel_mps2: f64,
    /// Deceleration `b_l` [m/s²] (positive) of the lead-aware terminal cost, default 0.5 m/s²;
    /// 0 disables it (the terminal state is then priced against the cap only).
    ///
    /// A slow lead far ahead binds only once the gap closes inside the horizon, so without
    /// this the ego holds the limit and brakes late (the simple scenario: 112 km/h held for
    /// ≈8 s toward a 70 km/h lead 250 m ahead, then braking). With it, the terminal state is
    /// also priced against the highest speed from which the ego, slowing at `b_l` after the
    /// horizon, still reaches each vehicle lead's speed (extrapolated at constant speed from
    /// the end of the horizon) at the required gap:
    /// `v_lead,ref = v_L(H) + √(2·b_l·max(0, gap(H) − s0 − τ·v_L(H)))`. A terminal speed above
    /// it will be braked away; the cost is the fuel it took to gain that speed,
    /// `w_f·(F(v̄, a_r) − F(v̄, 0))·(v_T − v_lead,ref)/a_r` (the re-acceleration formula of
    /// [`CostParams::terminal_reaccel_mps2`], so it is off when that is 0). The bundled sedan's
    /// fuel table reaches fuel cut-off at `a + g·sin θ ≤ −0.5 m/s²` at 30 m/s, so slowing at
    /// 0.5 m/s² needs no fuel and little braking. Stop lines are not anticipated (a red may
    /// turn green). The cost is only ever added (≥ 0), so the lower bounds of Γ stay valid.
    pub lead_anticipation_decel_mps2: f64,
}

impl Default for CostParams {
    fn default() -> Self {
        Self {
            fuel_weight_per_g: 1.0,
            progress_factor: 3.0,
            comfort_weight: 0.1,
            terminal_reaccel_mps2: 1.0,
            lead_anticipation_decel_mps2: 0.5,
        }
    }
}

/// Eco-Lane Selection (Algorithm 1 and Eq. (1)–(2) of the paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LaneSelectionParams {
    /// Penalty scale `s` [g·s²/m] of `P = s · v_ego / t_Δ`, default 1 g·s²/m.
    ///
    /// At 31 m/s (112 km/h) this gives P ≈ 31 g / t_Δ[s]: 31 g one second after a change —
    /// about the whole gain of leaving a lane behind a 70 km/h truck (≈15–40 g with the
    /// terminal cost) —, 6 g after 5 s, 2.5 g after 12 s. Back-to-back changes are thus
    /// blocked, while the return to the right after an overtake is not (it needs `P < k_r`,
    /// ≈0.8 g at highway speed: ≈40 s after the change out).
    pub penalty_scale_g_s2_per_m: f64,
    /// Cost threshold `C_Thr` [g], default 0 g: the current lane's cost `C_CF` must exceed it
    /// before any discretionary change is considered.
    ///
    /// Γ of any feasible plan exceeds the idle fuel over the horizon (≈1.3 g for 10 s), so the
    /// default keeps the gate open and leaves the decision to the cost comparison, the
    /// hysteresis and the penalty; raise it (e.g. to the cost of cruising at the limit,
    /// ≈15–20 g on a highway) to allow discretionary changes only when staying is expensive.
    pub cost_threshold_g: f64,
    /// Navigation threshold `D_Thr` [m], default 800 m: below this distance to the navigation
    /// deadline (exit, lane end) the discretionary logic is off and only the mandatory change
    /// toward the route's lane runs. 800 m leaves ≈25 s at 112 km/h for up to two mandatory
    /// changes of `T_lc` = 4 s each, with time to wait for gaps (cf. the 1–2 km advance
    /// signing of US freeway exits).
    pub nav_threshold_m: f64,
    /// Fixed part of the keep-right preference [g], default 0 g. The preference
    /// `k_r = keep_right_g + keep_right_fraction · Γ_free` is subtracted from the cost of the
    /// right lane and added to that of the left lane (symmetric, like MOBIL's keep-right bias
    /// `Δa_bias`), so that the ego returns right after an overtake once the right lane is about
    /// as good. The symmetry leaves a dead band of `2·(k_r + hysteresis + P)` between leaving
    /// and returning, so lanes of similar cost do not make the ego weave.
    ///
    /// The earlier default was a fixed 3 g: ≈ a quarter of Γ at 112 km/h, and more than the gain
    /// of a left lane running ≈3 m/s faster on Map A (≈1.5–3 g), so it blocked every highway
    /// change there and delayed the simple scenario's overtake. `keep_right_g = 3`,
    /// `keep_right_fraction = 0` restores it.
    pub keep_right_g: f64,
    /// Keep-right preference as a fraction [-] of `Γ_free = w_f · F(v_lim, 0) · H`, the cruise
    /// cost of the horizon at the speed limit at the ego on a free flat lane, default 0.07.
    ///
    /// Γ of a lane is mostly fuel and progress over the horizon, and both scale with `Γ_free`:
    /// a lane slower by a fraction `δ` of the limit costs about `(k_p − 1)·δ·Γ_free` more
    /// (progress weighted `k_p = 3` times the fuel it saves). Sized against `Γ_free`, the bias
    /// means the same at 50 km/h as at 112 km/h (0.71 g at 105 km/h, 0.82 g at 112 km/h with the
    /// bundled sedan's table, as `keep_right_g` in `/ego/plan`). 0.07·Γ_free plus the hysteresis stays below
    /// the gain of passing a lane 3 m/s (≈10 %) below the 105 km/h limit of Map A's highway
    /// (1.39 g with the synthetic test table, `Γ_free` = 11.9 g there, k_r = 0.83 g;
    /// `tests/lane_selection.rs`), while the return right after an overtake happens once
    /// `P < k_r` (see `hysteresis_right_g`).
    pub keep_right_fraction: f64,
    /// Whether discretionary changes are allowed on arterials (and ramps), default false: the
    /// paper evaluates MultiCruise on highway segments (Sec. V: "MultiCruise focuses on the
    /// discretionary lane-changing maneuvers on highways"). Mandatory changes happen on every
    /// road kind. The observation's `road_kind` says where the ego is.
    pub discretionary_on_arterials: bool,
    /// Hysteresis margin [g], default 0.5 g: a lane must be cheaper than the current one by
    /// more than this to be chosen, so that near-ties (numerical noise, a lead 0.1 m/s faster)
    /// do not trigger changes (changes to the right: `hysteresis_right_g`).
    pub hysteresis_g: f64,
    /// Hysteresis margin [g] of a change to the right, default 0 g: the keep-right preference
    /// alone decides (a tie goes right). Leaving right then needs a gain
    /// `G > k_r + hysteresis + P`, returning `G < k_r − P` (`G`: how much more the right lane
    /// costs without the preference), so the two never hold at once and the ego does not weave, while a small
    /// `k_r` neither blocks overtakes nor keeps the ego in the left lane for minutes (with the
    /// 0.5 g margin on both sides, a return needs `P < k_r − 0.5 g`). 0.5 restores the
    /// earlier symmetric margin.
    pub hysteresis_right_g: f64,
    /// Whether MultiCruise plans the adjacent lanes also at ticks where lane selection does not
    /// compare lanes, only to list them in the decision's explanation (`/ego/plan`), default
    /// false. Those ticks: off the highway (unless `discretionary_on_arterials`), within
    /// `nav_threshold_m` of the navigation deadline (the mandatory branch decides from the
    /// route alone), during a lane change or an abort, and the tick a change completes. With
    /// the default their explanation lists the current lane only; no decision changes
    /// (`planner/tests/decision_identity.rs` compares every decision with and without), and a
    /// tick there costs about a third of Eco-Cruise's three-lane work. `true` explains every
    /// lane at every tick, as before issue 12.
    pub explain_unused_lanes: bool,
}

impl Default for LaneSelectionParams {
    fn default() -> Self {
        Self {
            penalty_scale_g_s2_per_m: 1.0,
            cost_threshold_g: 0.0,
            nav_threshold_m: 800.0,
            keep_right_g: 0.0,
            keep_right_fraction: 0.07,
            discretionary_on_arterials: false,
            hysteresis_g: 0.5,
            hysteresis_right_g: 0.0,
            explain_unused_lanes: false,
        }
    }
}

/// Space checker (Fig. 3 of the paper) and the new follower's braking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SpaceCheckerParams {
    /// Safe braking limit `b_safe` [m/s²] (positive), default 4 m/s² (MOBIL's value): the new
    /// follower in the target lane must not need to brake harder than this.
    pub safe_decel_mps2: f64,
    /// IDM maximum acceleration `a` [m/s²] assumed for the new follower, default 1.5 m/s²
    /// (the traffic model's upper value).
    pub follower_max_accel_mps2: f64,
    /// IDM comfortable deceleration `b` [m/s²] assumed for the new follower, default 2 m/s².
    pub follower_comfortable_decel_mps2: f64,
    /// IDM acceleration exponent `δ` [-] of the new follower, default 4.
    pub follower_exponent: f64,
}

impl Default for SpaceCheckerParams {
    fn default() -> Self {
        Self {
            safe_decel_mps2: 4.0,
            follower_max_accel_mps2: 1.5,
            follower_comfortable_decel_mps2: 2.0,
            follower_exponent: 4.0,
        }
    }
}

/// Lane-change manoeuvre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LaneChangeParams {
    /// Duration of a lane change `T_lc` [s], default 4 s.
    pub duration_s: f64,
    /// Progress [-] (0..1) up to which the space check is re-run and a failed check aborts
    /// the change back to the origin lane, default 0.5 (the first half of the change).
    pub abort_window_progress: f64,
    /// Shortest return manoeuvre when aborting [s], default 1 s; an abort at progress `p`
    /// takes `max(p·T_lc, this)`.
    pub min_abort_duration_s: f64,
    /// Lateral fraction [-] (0 = origin lane centre, 1 = target lane centre) beyond which the
    /// ego has cleared the origin lane, default 0.77: its near side is then past the lane
    /// boundary, `fraction·W ≥ W/2 + w/2`, i.e. `0.5 + w/(2·W)` = 0.763 for the harness's
    /// 1.84 m wide ego in 3.5 m lanes, rounded up. From there on the origin lane's lead no
    /// longer constrains the command; before it (and while aborting) both lanes' leads do.
    /// 1 keeps the origin lane's lead until the change completes (the earlier behaviour,
    /// which braked the ego for a slow lead it was already passing).
    pub origin_clear_fraction: f64,
}

impl Default for LaneChangeParams {
    fn default() -> Self {
        Self {
            duration_s: 4.0,
            abort_window_progress: 0.5,
            min_abort_duration_s: 1.0,
            origin_clear_fraction: 0.77,
        }
    }
}

/// Emergency fallback (IDM-like braking) when no candidate is feasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FallbackParams {
    /// Strongest fallback deceleration [m/s²] (positive), default 8 m/s² (near the tyre
    /// limit on dry asphalt). Fallback commands lie in `[−this, a_max]`.
    pub max_decel_mps2: f64,
    /// IDM comfortable deceleration `b` [m/s²] of the fallback law, default 3 m/s².
    pub comfortable_decel_mps2: f64,
}

impl Default for FallbackParams {
    fn default() -> Self {
        Self {
            max_decel_mps2: 8.0,
            comfortable_decel_mps2: 3.0,
        }
    }
}

/// What Eco-Cruise in the current lane respects while a mandatory lane change is refused by the
/// space checker (see `mandatory.rs`). Not in the paper, which only requires that navigation is
/// never overturned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MandatoryParams {
    /// Whether a blocked mandatory change constrains the current lane, default true. `false`
    /// restores the earlier behaviour (the ego waits at its own speed and may pass the deadline
    /// in a lane the route leaves, which the harness fails as a missed exit).
    pub enabled: bool,
    /// Distance [m] before the navigation deadline of the virtual stop point *per lane still
    /// to cross*, default 10 m: an ego `n` lanes from the route's lane stops
    /// `n · stop_margin` (another `s0` before it) before the deadline, so that lanes that all
    /// end at the deadline leave each remaining change room of its own. With `n` = 1 the ego
    /// stops with its centre well inside the lane that still exists, and a change started
    /// from standstill there crosses the lane boundary (half of `T_lc` = 2 s at ≤ `a_max` =
    /// 2 m/s², ≤ 4 m) before the lane ends; 10 m is also more than the harness's enterable
    /// look-ahead of a standing ego (one car length, 4.9 m, beyond its front). The stop point
    /// also holds while the ego straddles two lanes in a change that may still end in a lane
    /// the route leaves (within the abort window, or aborting), so an abort never carries the
    /// ego past it.
    pub stop_margin_m: f64,
    /// Deceleration [m/s²] of the virtual lead the ego follows to drop behind the vehicle that
    /// blocks the gap, default 1.5 m/s²: half of `|a_min|` (3 m/s²), a comfortable braking that
    /// leaves room under `a_min` for the own lane's lead and the stop point.
    pub yield_decel_mps2: f64,
    /// How much slower than the blocking vehicle [m/s] the ego drops back, default 5 m/s: the
    /// target lane's gaps then pass the ego at ≥ 5 m/s, so the ~50 m box at highway speed
    /// (`2 s0 + τ·v` plus a car length) clears behind a blocker alongside within ~10 s, well
    /// inside `D_Thr` = 800 m.
    pub yield_speed_margin_mps: f64,
}

impl Default for MandatoryParams {
    fn default() -> Self {
        Self {
            enabled: true,
            stop_margin_m: 10.0,
            yield_decel_mps2: 1.5,
            yield_speed_margin_mps: 5.0,
        }
    }
}

/// A parameter outside its allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("planner parameter `{field}` = {value}: {allowed}")]
pub struct ParamsError {
    /// Dotted path of the field, e.g. `horizon.sample_dt_s`.
    pub field: &'static str,
    /// The offending value (the first offending element for lists).
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

impl PlannerParams {
    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), ParamsError> {
        fn check(
            field: &'static str,
            value: f64,
            ok: bool,
            allowed: &'static str,
        ) -> Result<(), ParamsError> {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ParamsError {
                    field,
                    value,
                    allowed,
                })
            }
        }
        let h = &self.horizon;
        check(
            "horizon.horizon_s",
            h.horizon_s,
            h.horizon_s > 0.0 && h.horizon_s <= 60.0,
            "must be in (0, 60] s",
        )?;
        check(
            "horizon.sample_dt_s",
            h.sample_dt_s,
            h.sample_dt_s > 0.0
                && h.sample_dt_s <= h.horizon_s
                && h.horizon_s / h.sample_dt_s <= 10_000.0,
            "must be in (0, horizon_s] s with at most 10 000 samples",
        )?;
        check(
            "horizon.command_lookahead_s",
            h.command_lookahead_s,
            h.command_lookahead_s >= 0.0 && h.command_lookahead_s <= h.horizon_s,
            "must be in [0, horizon_s] s",
        )?;
        check(
            "horizon.road_sample_spacing_m",
            h.road_sample_spacing_m,
            h.road_sample_spacing_m >= 0.1 && h.road_sample_spacing_m <= 50.0,
            "must be in [0.1, 50] m",
        )?;
        let c = &self.candidates;
        if c.durations_s.is_empty() {
            return Err(ParamsError {
                field: "candidates.durations_s",
                value: f64::NAN,
                allowed: "must list at least one duration",
            });
        }
        for &t in &c.durations_s {
            check(
                "candidates.durations_s",
                t,
                t > 0.0 && t <= h.horizon_s,
                "each must be in (0, horizon_s] s",
            )?;
        }
        check(
            "candidates.speed_step_mps",
            c.speed_step_mps,
            c.speed_step_mps >= 0.05,
            "must be ≥ 0.05 m/s",
        )?;
        for &d in &c.following_offsets_m {
            check(
                "candidates.following_offsets_m",
                d,
                d.abs() <= 100.0,
                "each must be within ±100 m",
            )?;
        }
        let l = &self.limits;
        check(
            "limits.accel_min_mps2",
            l.accel_min_mps2,
            l.accel_min_mps2 < 0.0,
            "must be < 0 m/s²",
        )?;
        check(
            "limits.accel_max_mps2",
            l.accel_max_mps2,
            l.accel_max_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        check(
            "limits.jerk_max_mps3",
            l.jerk_max_mps3,
            l.jerk_max_mps3 > 0.0,
            "must be > 0 m/s³",
        )?;
        check(
            "limits.lateral_accel_max_mps2",
            l.lateral_accel_max_mps2,
            l.lateral_accel_max_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        let f = &self.following;
        check(
            "following.standstill_gap_m",
            f.standstill_gap_m,
            f.standstill_gap_m >= 0.0,
            "must be ≥ 0 m",
        )?;
        check(
            "following.time_headway_s",
            f.time_headway_s,
            f.time_headway_s >= 0.0,
            "must be ≥ 0 s",
        )?;
        check(
            "following.stop_line_decel_mps2",
            f.stop_line_decel_mps2,
            f.stop_line_decel_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        let w = &self.cost;
        check(
            "cost.fuel_weight_per_g",
            w.fuel_weight_per_g,
            w.fuel_weight_per_g >= 0.0,
            "must be ≥ 0 /g",
        )?;
        check(
            "cost.progress_factor",
            w.progress_factor,
            w.progress_factor >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "cost.comfort_weight",
            w.comfort_weight,
            w.comfort_weight >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "cost.terminal_reaccel_mps2",
            w.terminal_reaccel_mps2,
            w.terminal_reaccel_mps2 >= 0.0,
            "must be ≥ 0 m/s² (0 disables the terminal cost)",
        )?;
        check(
            "cost.lead_anticipation_decel_mps2",
            w.lead_anticipation_decel_mps2,
            w.lead_anticipation_decel_mps2 >= 0.0,
            "must be ≥ 0 m/s² (0 disables the lead-aware terminal cost)",
        )?;
        let s = &self.lane_selection;
        check(
            "lane_selection.penalty_scale_g_s2_per_m",
            s.penalty_scale_g_s2_per_m,
            s.penalty_scale_g_s2_per_m >= 0.0,
            "must be ≥ 0 g·s²/m",
        )?;
        check(
            "lane_selection.cost_threshold_g",
            s.cost_threshold_g,
            true,
            "must be finite (g)",
        )?;
        check(
            "lane_selection.nav_threshold_m",
            s.nav_threshold_m,
            s.nav_threshold_m >= 0.0,
            "must be ≥ 0 m",
        )?;
        check(
            "lane_selection.keep_right_g",
            s.keep_right_g,
            s.keep_right_g >= 0.0,
            "must be ≥ 0 g",
        )?;
        check(
            "lane_selection.keep_right_fraction",
            s.keep_right_fraction,
            (0.0..=1.0).contains(&s.keep_right_fraction),
            "must be in [0, 1]",
        )?;
        check(
            "lane_selection.hysteresis_g",
            s.hysteresis_g,
            s.hysteresis_g >= 0.0,
            "must be ≥ 0 g",
        )?;
        check(
            "lane_selection.hysteresis_right_g",
            s.hysteresis_right_g,
            s.hysteresis_right_g >= 0.0,
            "must be ≥ 0 g",
        )?;
        let k = &self.space_checker;
        check(
            "space_checker.safe_decel_mps2",
            k.safe_decel_mps2,
            k.safe_decel_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        check(
            "space_checker.follower_max_accel_mps2",
            k.follower_max_accel_mps2,
            k.follower_max_accel_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        check(
            "space_checker.follower_comfortable_decel_mps2",
            k.follower_comfortable_decel_mps2,
            k.follower_comfortable_decel_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        check(
            "space_checker.follower_exponent",
            k.follower_exponent,
            k.follower_exponent > 0.0,
            "must be > 0",
        )?;
        let m = &self.lane_change;
        check(
            "lane_change.duration_s",
            m.duration_s,
            m.duration_s > 0.0,
            "must be > 0 s",
        )?;
        check(
            "lane_change.abort_window_progress",
            m.abort_window_progress,
            (0.0..=1.0).contains(&m.abort_window_progress),
            "must be in [0, 1]",
        )?;
        check(
            "lane_change.min_abort_duration_s",
            m.min_abort_duration_s,
            m.min_abort_duration_s > 0.0,
            "must be > 0 s",
        )?;
        check(
            "lane_change.origin_clear_fraction",
            m.origin_clear_fraction,
            m.origin_clear_fraction > 0.0 && m.origin_clear_fraction <= 1.0,
            "must be in (0, 1]",
        )?;
        let y = &self.mandatory;
        check(
            "mandatory.stop_margin_m",
            y.stop_margin_m,
            y.stop_margin_m >= 0.0,
            "must be ≥ 0 m",
        )?;
        check(
            "mandatory.yield_decel_mps2",
            y.yield_decel_mps2,
            y.yield_decel_mps2 > 0.0 && y.yield_decel_mps2 <= -l.accel_min_mps2,
            "must be > 0 and ≤ −limits.accel_min_mps2 (m/s², positive)",
        )?;
        check(
            "mandatory.yield_speed_margin_mps",
            y.yield_speed_margin_mps,
            y.yield_speed_margin_mps >= 0.0,
            "must be ≥ 0 m/s",
        )?;
        let b = &self.fallback;
        check(
            "fallback.max_decel_mps2",
            b.max_decel_mps2,
            b.max_decel_mps2 >= -l.accel_min_mps2,
            "must be ≥ −limits.accel_min_mps2 (m/s², positive)",
        )?;
        check(
            "fallback.comfortable_decel_mps2",
            b.comfortable_decel_mps2,
            b.comfortable_decel_mps2 > 0.0,
            "must be > 0 m/s²",
        )?;
        Ok(())
    }

    /// Number of samples `N = round(H / Δt)` after t = 0.
    pub fn sample_count(&self) -> usize {
        (self.horizon.horizon_s / self.horizon.sample_dt_s)
            .round()
            .max(1.0) as usize
    }
}

/// The time of sample `k` of spacing `dt_s` [s]: `k·Δt`, for `k < 2^32` (Eco-Cruise caps its
/// sample count there; validated parameters have at most 10 000), with `k` converted to f64
/// from a `u32` — the same value as from the `usize`, by a cheaper conversion.
#[inline(always)]
pub fn sample_time_s(k: usize, dt_s: f64) -> f64 {
    sample_count_f64(k) * dt_s
}

/// `k as f64` for a sample index or count `k < 2^32` (the cap of [`sample_time_s`]): the same
/// value, converted from a `u32`.
#[inline(always)]
pub fn sample_count_f64(k: usize) -> f64 {
    debug_assert!(u32::try_from(k).is_ok(), "sample index {k} ≥ 2^32");
    f64::from(k as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlannerParams::default().validate().unwrap();
        assert_eq!(PlannerParams::default().sample_count(), 100);
    }

    #[test]
    fn invalid_field_is_named() {
        let mut p = PlannerParams::default();
        p.horizon.sample_dt_s = 0.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "horizon.sample_dt_s");
        assert!(e.to_string().contains("horizon.sample_dt_s"));
        let mut p = PlannerParams::default();
        p.limits.accel_min_mps2 = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "limits.accel_min_mps2");
    }

    #[test]
    fn partial_json_fills_defaults() {
        let p: PlannerParams =
            serde_json::from_str(r#"{"lane_selection": {"keep_right_g": 2.0}}"#).unwrap();
        assert_eq!(p.lane_selection.keep_right_g, 2.0);
        assert_eq!(p.lane_selection.nav_threshold_m, 800.0);
        assert_eq!(p.horizon, HorizonParams::default());
    }
}
