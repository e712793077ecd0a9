//! Decision-identity guard for performance work on the planner: MultiCruise and the
//! lane-following baseline are driven over many deterministic, varied observations — closed
//! loops (so the lane-change state machine starts, completes and aborts changes) on curved,
//! graded roads with signals and navigation deadlines, and single observations with leads and
//! rears in every lane — and every `Decision` is folded into a digest: every f64 by its bits,
//! every integer, bool and string (lane choice, reason, events, Γ breakdowns, candidate
//! summaries, candidate counts) through its serde form.
//!
//! The golden digests were recorded from the planner before the optimisations of issue 12;
//! an optimisation that changes any bit of any decision fails here. The mandatory yield of
//! issue 8 (`src/mandatory.rs`) deliberately changes decisions where a mandatory change is
//! blocked: with it switched off (`mandatory.enabled = false`) every group still gives the
//! recorded digest; with it on the groups that contain a blocked mandatory change have new
//! digests, and `changes_start_only_at_a_blocked_mandatory_change` shows that every decision
//! differs only from such a tick on. A deliberate change of the
//! method must be documented in README.md and re-recorded here, as for issue 9 (the running
//! minimum of the cap ahead; print the new digests with
//! `DECISION_DIGEST_PRINT=1 cargo test --release -p multicruise-planner --test decision_identity
//! -- --nocapture`).

use multicruise_planner::observation::{
    EgoState, LaneObservation, LaneRole, NavigationGoal, Observation, PreviewPoint, RoadKind,
    SignalObservation, SignalState, VehicleObservation,
};
use multicruise_planner::testing::{
    ClosedLoop, ScriptedVehicle, curved_graded_preview, kmh, synthetic_fuel_table,
};
use multicruise_planner::{
    Decision, DecisionReason, LaneChangeEvent, LaneChangeState, LaneFollowing, MultiCruise,
    Planner, PlannerParams,
};
use serde_json::Value;

/// FNV-1a, 64 bit: stable across platforms and Rust versions.
#[derive(Debug, Clone, Copy)]
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn tag(&mut self, t: u8) {
        self.bytes(&[t]);
    }

    /// Folds a serde value in: numbers by their bits, keys and strings by their bytes.
    fn value(&mut self, v: &Value) {
        match v {
            Value::Null => self.tag(0),
            Value::Bool(b) => self.bytes(&[1, u8::from(*b)]),
            Value::Number(n) => {
                if let Some(u) = n.as_u64() {
                    self.tag(2);
                    self.bytes(&u.to_le_bytes());
                } else if let Some(i) = n.as_i64() {
                    self.tag(3);
                    self.bytes(&i.to_le_bytes());
                } else {
                    self.tag(4);
                    self.bytes(&n.as_f64().unwrap().to_bits().to_le_bytes());
                }
            }
            Value::String(s) => {
                self.tag(5);
                self.bytes(&(s.len() as u64).to_le_bytes());
                self.bytes(s.as_bytes());
            }
            Value::Array(a) => {
                self.tag(6);
                self.bytes(&(a.len() as u64).to_le_bytes());
                a.iter().for_each(|x| self.value(x));
            }
            Value::Object(o) => {
                self.tag(7);
                self.bytes(&(o.len() as u64).to_le_bytes());
                for (k, x) in o {
                    self.bytes(k.as_bytes());
                    self.value(x);
                }
            }
        }
    }

    fn decision(&mut self, d: &Decision) {
        // f64 fields straight from the struct too (serde maps a NaN to null).
        self.bytes(&d.time_s.to_bits().to_le_bytes());
        self.bytes(&d.accel_cmd_mps2.to_bits().to_le_bytes());
        self.value(&serde_json::to_value(d).expect("a decision serialises"));
    }
}

/// Deterministic pseudo-random numbers (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `[lo, hi)`.
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    fn chance(&mut self, p: f64) -> bool {
        self.range(0.0, 1.0) < p
    }
}

/// The planner as recorded, with the mandatory yield only, or as it is now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Every later change switched off ([`recorded_params`]): must reproduce the recorded
    /// digests bit for bit.
    Recorded,
    /// As recorded plus the mandatory yield of `src/mandatory.rs` (`mandatory.enabled`).
    MandatoryYield,
    /// Defaults: the mandatory yield and the planner fixes of issue 9 (a)–(d).
    Current,
}

fn params(mode: Mode) -> PlannerParams {
    let mut p = params_skipping_unused_lanes(mode);
    // The digests fold in every lane's explanation, so they are taken with every lane planned
    // at every tick; `skipping_unused_lanes_changes_only_their_explanation` shows that the
    // default, which skips lanes no decision looks at, decides the same.
    p.lane_selection.explain_unused_lanes = true;
    p
}

/// The parameters of `mode` with the default `explain_unused_lanes` (false: the adjacent
/// lanes are planned only where lane selection compares lanes).
fn params_skipping_unused_lanes(mode: Mode) -> PlannerParams {
    let mut p = PlannerParams::default();
    match mode {
        Mode::Recorded => recorded_params(&mut p),
        Mode::MandatoryYield => {
            recorded_params(&mut p);
            p.mandatory.enabled = true;
        }
        Mode::Current => {}
    }
    p
}

/// The planner as recorded: every later fix switched off by its parameter.
fn recorded_params(p: &mut PlannerParams) {
    // src/mandatory.rs: a blocked mandatory change does not constrain the current lane.
    p.mandatory.enabled = false;
    // Issue 9 (a): no lead-aware terminal cost.
    p.cost.lead_anticipation_decel_mps2 = 0.0;
    // Issue 9 (b): a fixed 3 g keep-right preference.
    p.lane_selection.keep_right_g = 3.0;
    p.lane_selection.keep_right_fraction = 0.0;
    p.lane_selection.hysteresis_right_g = 0.5;
    // Issue 9 (c): the origin lane's lead constrains until the change completes.
    p.lane_change.origin_clear_fraction = 1.0;
    // Issue 9 (d): every observation here is on a highway, so this changes nothing either way.
    p.lane_selection.discretionary_on_arterials = true;
}

fn multicruise_in(mode: Mode) -> MultiCruise {
    MultiCruise::new(params(mode), synthetic_fuel_table()).unwrap()
}

fn lane_following_in(mode: Mode) -> LaneFollowing {
    LaneFollowing::new(params(mode), synthetic_fuel_table()).unwrap()
}

/// Summary of a run, to show the scenarios exercise what they should.
#[derive(Debug, Default)]
struct Tally {
    ticks: usize,
    started: usize,
    completed: usize,
    aborted: usize,
    fallback: usize,
    reasons: std::collections::BTreeMap<String, usize>,
}

impl Tally {
    fn add(&mut self, d: &Decision) {
        self.ticks += 1;
        self.fallback += usize::from(d.fallback);
        for e in &d.events {
            match e {
                LaneChangeEvent::Started { .. } => self.started += 1,
                LaneChangeEvent::Completed { .. } => self.completed += 1,
                LaneChangeEvent::Aborted { .. } => self.aborted += 1,
                LaneChangeEvent::AbortCompleted { .. } => {}
            }
        }
        let reason = serde_json::to_value(&d.explanation.reason).unwrap();
        *self
            .reasons
            .entry(reason["reason"].as_str().unwrap_or("?").to_owned())
            .or_default() += 1;
    }
}

/// A road preview with curvature, grade and speed-limit changes as functions of `s`.
fn varied_preview(from_s_m: f64, length_m: f64, spacing_m: f64, seed: f64) -> Vec<PreviewPoint> {
    let n = (length_m / spacing_m).ceil() as usize;
    (0..=n)
        .map(|i| {
            let s = from_s_m + spacing_m * i as f64;
            let x = s + 137.0 * seed;
            let limit = if (x / 700.0).rem_euclid(3.0) < 1.0 {
                kmh(80.0)
            } else if (x / 700.0).rem_euclid(3.0) < 2.0 {
                kmh(112.0)
            } else {
                kmh(100.0)
            };
            PreviewPoint {
                s_m: s,
                speed_limit_mps: limit,
                curvature_per_m: if (x / 450.0).rem_euclid(2.0) < 1.0 {
                    (x / 90.0).sin() / 220.0
                } else {
                    0.0
                },
                grade_rad: 0.04 * (x / 310.0).sin() + 0.01 * (x / 57.0).cos(),
            }
        })
        .collect()
}

/// A closed loop on a varied road: ego point mass at 10 ms steps, scripted vehicles, planner at
/// 10 Hz, signals cycling, an optional navigation deadline.
struct VariedLoop<P: Planner> {
    planner: P,
    ego: EgoState,
    lanes: usize,
    vehicles: Vec<ScriptedVehicle>,
    /// Stop lines with (period, red share) of their cycle [s].
    signals: Vec<(f64, f64, f64)>,
    exit: Option<(f64, usize)>,
    seed: f64,
    time_s: f64,
    command_mps2: f64,
}

impl<P: Planner> VariedLoop<P> {
    fn lane_obs(&self, lane: usize) -> LaneObservation {
        let front = self.ego.s_m;
        let centre = front - 0.5 * self.ego.length_m;
        let rear_s = front - self.ego.length_m;
        let (mut lead, mut rear): (Option<VehicleObservation>, Option<VehicleObservation>) =
            (None, None);
        for v in self.vehicles.iter().filter(|v| v.lane == lane) {
            let vo = |gap_m| VehicleObservation {
                gap_m,
                v_mps: v.v_mps,
                a_mps2: if self.time_s >= v.accel_from_s {
                    v.accel_mps2
                } else {
                    0.0
                },
                length_m: v.length_m,
            };
            if v.s_m - 0.5 * v.length_m >= centre {
                let gap = v.s_m - v.length_m - front;
                if gap < 250.0 && lead.is_none_or(|l| gap < l.gap_m) {
                    lead = Some(vo(gap));
                }
            } else {
                let gap = rear_s - v.s_m;
                if gap < 150.0 && rear.is_none_or(|r| gap < r.gap_m) {
                    rear = Some(vo(gap));
                }
            }
        }
        LaneObservation {
            enterable: true,
            lead,
            rear,
        }
    }

    fn observation(&self) -> Observation {
        let lane = self.ego.lane;
        Observation {
            time_s: self.time_s,
            ego: self.ego,
            lane_count: self.lanes,
            current_lane: self.lane_obs(lane),
            left_lane: (lane + 1 < self.lanes).then(|| self.lane_obs(lane + 1)),
            right_lane: (lane > 0).then(|| self.lane_obs(lane - 1)),
            road_preview: varied_preview(self.ego.s_m - 12.0, 520.0, 10.0, self.seed),
            signals: self
                .signals
                .iter()
                .filter(|s| s.0 > self.ego.s_m - 50.0)
                .map(|&(s, period, red)| {
                    let phase = self.time_s.rem_euclid(period);
                    let (state, to_change) = if phase < red {
                        (SignalState::Red, red - phase)
                    } else if phase < red + 3.0 {
                        (SignalState::Yellow, red + 3.0 - phase)
                    } else {
                        (SignalState::Green, period - phase)
                    };
                    SignalObservation {
                        stop_line_s_m: s,
                        state,
                        time_to_change_s: to_change,
                    }
                })
                .collect(),
            navigation: self.exit.map(|(s, lane)| NavigationGoal {
                distance_m: s - self.ego.s_m,
                lane,
            }),
            road_kind: RoadKind::Highway,
        }
    }

    fn run(&mut self, ticks: usize, digest: &mut Digest, tally: &mut Tally) {
        for _ in 0..ticks {
            let d = self.tick();
            digest.decision(&d);
            tally.add(&d);
        }
    }

    /// One planner tick and its ten 10 ms integration steps.
    fn tick(&mut self) -> Decision {
        {
            let d = self.planner.plan(&self.observation());
            for e in &d.events {
                if let LaneChangeEvent::Completed { target, .. } = *e {
                    self.ego.lane = target;
                }
            }
            self.command_mps2 = d.accel_cmd_mps2;
            for _ in 0..10 {
                let dt = 0.01;
                let a = self.command_mps2;
                let v = self.ego.v_mps;
                if v + a * dt < 0.0 {
                    self.ego.s_m += if a < 0.0 { v * v / (-2.0 * a) } else { 0.0 };
                    self.ego.v_mps = 0.0;
                    self.ego.a_mps2 = -v / dt;
                } else {
                    self.ego.s_m += v * dt + 0.5 * a * dt * dt;
                    self.ego.v_mps = v + a * dt;
                    self.ego.a_mps2 = a;
                }
                for veh in &mut self.vehicles {
                    let a = if self.time_s >= veh.accel_from_s {
                        veh.accel_mps2
                    } else {
                        0.0
                    };
                    let v = veh.v_mps;
                    if v + a * dt < 0.0 {
                        veh.s_m += if a < 0.0 { v * v / (-2.0 * a) } else { 0.0 };
                        veh.v_mps = 0.0;
                    } else {
                        veh.s_m += v * dt + 0.5 * a * dt * dt;
                        veh.v_mps = (v + a * dt).min(veh.max_speed_mps);
                    }
                }
                self.time_s += dt;
            }
            d
        }
    }
}

/// A varied closed loop: `lanes` lanes, random traffic, signals, maybe an exit.
fn varied_loop<P: Planner>(planner: P, seed: u64) -> VariedLoop<P> {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ seed.wrapping_mul(0x1000_0000_01b3));
    let lanes = 1 + rng.below(4);
    let lane = rng.below(lanes);
    let v0 = rng.range(5.0, 31.0);
    let mut vehicles = Vec::new();
    for l in 0..lanes {
        for _ in 0..rng.below(4) {
            let mut v =
                ScriptedVehicle::constant(l, rng.range(-120.0, 260.0), rng.range(8.0, 33.0));
            if rng.chance(0.4) {
                v.accel_mps2 = rng.range(-3.5, 1.5);
                v.accel_from_s = rng.range(0.0, 30.0);
                v.max_speed_mps = rng.range(20.0, 34.0);
            }
            // Not overlapping the ego at the start.
            if (v.s_m - 0.0).abs() > 12.0 || l != lane {
                vehicles.push(v);
            }
        }
    }
    let signals = (0..rng.below(3))
        .map(|k| {
            (
                rng.range(150.0, 500.0) + 600.0 * k as f64,
                rng.range(20.0, 60.0),
                rng.range(5.0, 25.0),
            )
        })
        .collect();
    let exit = rng
        .chance(0.4)
        .then(|| (rng.range(600.0, 1800.0), rng.below(lanes)));
    VariedLoop {
        planner,
        ego: EgoState {
            s_m: 0.0,
            v_mps: v0,
            a_mps2: 0.0,
            lane,
            length_m: 4.9,
        },
        lanes,
        vehicles,
        signals,
        exit,
        seed: seed as f64,
        time_s: 0.0,
        command_mps2: 0.0,
    }
}

/// A random single observation: leads and rears in every lane, signals, navigation, grades,
/// curvature, limits, ego state; occasionally invalid.
fn random_observation(rng: &mut Rng, time_s: f64) -> Observation {
    let lanes = 1 + rng.below(4);
    let lane = rng.below(lanes);
    let s = rng.range(0.0, 5000.0);
    let veh = |rng: &mut Rng, ahead: bool| {
        rng.chance(0.7).then(|| VehicleObservation {
            gap_m: if ahead {
                rng.range(-3.0, 180.0)
            } else {
                rng.range(-3.0, 120.0)
            },
            v_mps: rng.range(0.0, 35.0),
            a_mps2: rng.range(-4.0, 2.0),
            length_m: rng.range(4.0, 12.0),
        })
    };
    let lane_obs = |rng: &mut Rng| LaneObservation {
        enterable: rng.chance(0.85),
        lead: veh(rng, true),
        rear: veh(rng, false),
    };
    let current_lane = lane_obs(rng);
    let left_lane = (lane + 1 < lanes).then(|| lane_obs(rng));
    let right_lane = (lane > 0).then(|| lane_obs(rng));
    let spacing = [1.0, 5.0, 10.0, 25.0][rng.below(4)];
    let mut road_preview = varied_preview(
        s - rng.range(0.0, 20.0),
        500.0,
        spacing,
        rng.range(0.0, 50.0),
    );
    if rng.chance(0.3) {
        // A flat straight stretch (the uniform-road shortcut of the cost).
        for p in road_preview.iter_mut() {
            p.curvature_per_m = 0.0;
            p.grade_rad = 0.0;
            p.speed_limit_mps = kmh(112.0);
        }
    }
    if rng.chance(0.1) {
        road_preview.truncate(1 + rng.below(3));
    }
    let signals = (0..rng.below(3))
        .map(|_| SignalObservation {
            stop_line_s_m: s + rng.range(-20.0, 300.0),
            state: [SignalState::Red, SignalState::Yellow, SignalState::Green][rng.below(3)],
            time_to_change_s: rng.range(0.0, 30.0),
        })
        .collect();
    let navigation = rng.chance(0.35).then(|| NavigationGoal {
        distance_m: rng.range(-50.0, 1500.0),
        lane: rng.below(lanes + 1),
    });
    let mut o = Observation {
        time_s,
        ego: EgoState {
            s_m: s,
            v_mps: if rng.chance(0.05) {
                0.0
            } else {
                rng.range(0.0, 36.0)
            },
            a_mps2: rng.range(-3.5, 2.5),
            lane,
            length_m: 4.9,
        },
        lane_count: lanes,
        current_lane,
        left_lane,
        right_lane,
        road_preview,
        signals,
        navigation,
        road_kind: RoadKind::Highway,
    };
    if rng.chance(0.02) {
        o.ego.v_mps = -1.0;
    }
    o
}

fn check(mode: Mode, name: &str, digest: Digest, tally: &Tally) {
    eprintln!("{mode:?} {name}: {:#018x} {tally:?}", digest.0);
    if std::env::var_os("DECISION_DIGEST_PRINT").is_some() {
        println!("{mode:?} (\"{name}\", {:#018x}),", digest.0);
        return;
    }
    let golden = golden(mode, name);
    assert_eq!(
        digest.0, golden,
        "{mode:?} {name}: decisions differ from the recorded ones ({:#018x} vs {golden:#018x})",
        digest.0
    );
}

fn golden(mode: Mode, name: &str) -> u64 {
    match mode {
        Mode::Recorded => GOLDEN,
        Mode::MandatoryYield => GOLDEN_MANDATORY_YIELD,
        Mode::Current => GOLDEN_CURRENT,
    }
    .iter()
    .find(|(n, _)| *n == name)
    .map(|&(_, g)| g)
    .unwrap_or_else(|| panic!("no golden digest for {name}"))
}

/// Recorded from the original planner (commit 0fb4a89); reproduced by [`Mode::Recorded`].
/// Re-recorded for issue 9: the road table's cap is the lowest cap from the ego onwards
/// (`feasibility::RoadTable`), which changes every group whose road has a cap that rises
/// ahead of the ego (random, varied); the uniform roads (heavy, simple, platoon) keep theirs.
const GOLDEN: &[(&str, u64)] = &[
    ("heavy", 0x7bbd0715541ed61b),
    ("simple/multicruise", 0x4c655ba91a3d0dc7),
    ("simple/lane_following", 0xc8bea0a75efc634f),
    ("platoon_braking_red", 0xe89d579a38e8d391),
    ("random/fresh", 0x62f8c7187dea2dd4),
    ("random/sequence", 0x79f8d03aa7bc3714),
    ("varied/multicruise", 0xe728e82bffd6e17c),
    ("varied/lane_following", 0x4e7f225c2a4ca487),
];

/// The recorded planner plus the mandatory yield (`src/mandatory.rs`); groups without a blocked
/// mandatory change keep the recorded digest (see
/// `changes_start_only_at_a_blocked_mandatory_change`). Re-recorded for issue 8 (blocked
/// mandatory changes in heavy traffic): `random/*` only, the groups with mandatory changes
/// whose stop point now constrains: the stop margin per lane still to cross (a blocked change
/// two lanes from the route's) and the stop point held while a mandatory change is under way
/// or aborting each change both groups; the others keep theirs.
const GOLDEN_MANDATORY_YIELD: &[(&str, u64)] = &[
    ("heavy", 0x7bbd0715541ed61b),
    ("simple/multicruise", 0x4c655ba91a3d0dc7),
    ("simple/lane_following", 0xc8bea0a75efc634f),
    ("platoon_braking_red", 0xe89d579a38e8d391),
    ("random/fresh", 0x55f75d6773441aac),
    ("random/sequence", 0x04fad0e0ee3ae78f),
    ("varied/multicruise", 0xe728e82bffd6e17c),
    ("varied/lane_following", 0x4e7f225c2a4ca487),
];

/// The planner as it is now (defaults), re-recorded for issue 9. Which fix changes which group
/// (each fix alone on top of [`Mode::MandatoryYield`], digests compared when re-recording):
/// - (a) lead-aware terminal cost: all eight groups (Eco-Cruise now prices vehicle leads
///   beyond the horizon, under both protocols);
/// - (b) keep-right sized by `Γ_free`, no hysteresis toward the right: every MultiCruise group (`heavy`, `simple/multicruise`,
///   `platoon_braking_red`, `random/*`, `varied/multicruise`; the explanation reports `k_r`),
///   not the lane-following ones;
/// - (c) origin lead dropped once the ego has cleared the origin lane: the groups with changes
///   that get past that point (`simple/multicruise`, `platoon_braking_red`,
///   `varied/multicruise`), not `heavy` or `random/*` (their changes never get that far);
/// - (d) discretionary changes on highways only: none (every observation here is on a
///   highway; `tests/lane_selection.rs` covers arterials);
/// - and, merged afterwards, the road table's running-minimum cap (see [`GOLDEN`]): the groups
///   whose cap rises ahead (`random/*`, `varied/*`).
///
/// Re-recorded for issue 8: `random/*` change by the two mandatory mechanisms (stop margin per
/// lane still to cross, stop point while straddling; as in [`GOLDEN_MANDATORY_YIELD`]);
/// `varied/*` do not change with them.
const GOLDEN_CURRENT: &[(&str, u64)] = &[
    ("heavy", 0x15dd4b04abd604f2),
    ("simple/multicruise", 0x8f051a5f599dfcc9),
    ("simple/lane_following", 0xbd2cb418aab3ee13),
    ("platoon_braking_red", 0xcb435aafb74721c1),
    ("random/fresh", 0xde996a4f616ee05d),
    ("random/sequence", 0x807a07ce54b8f655),
    ("varied/multicruise", 0xf5eddb6fba676950),
    ("varied/lane_following", 0xffd1d79a3ced86a2),
];

fn paper_scenario_closed_loops(mode: Mode) {
    for (name, mc) in [
        ("simple/multicruise", true),
        ("simple/lane_following", false),
    ] {
        let limit = kmh(112.0);
        let (mut digest, mut tally) = (Digest::new(), Tally::default());
        let mut on = |d: &Decision| {
            digest.decision(d);
            tally.add(d);
        };
        if mc {
            let mut sim = ClosedLoop::new(multicruise_in(mode), 3, 0, limit, limit);
            sim.vehicles
                .push(ScriptedVehicle::constant(0, 200.0, kmh(70.0)));
            sim.run_until(80.0, |_, d| on(d));
        } else {
            let mut sim = ClosedLoop::new(lane_following_in(mode), 3, 0, limit, limit);
            sim.vehicles
                .push(ScriptedVehicle::constant(0, 200.0, kmh(70.0)));
            sim.run_until(80.0, |_, d| on(d));
        }
        check(mode, name, digest, &tally);
    }
    // A passing platoon, a braking lead, a red signal.
    let (mut digest, mut tally) = (Digest::new(), Tally::default());
    let limit = kmh(112.0);
    let mut sim = ClosedLoop::new(multicruise_in(mode), 2, 0, limit, limit);
    sim.vehicles
        .push(ScriptedVehicle::constant(0, 150.0, kmh(70.0)));
    for k in 0..3 {
        sim.vehicles.push(ScriptedVehicle::constant(
            1,
            -20.0 - 40.0 * k as f64,
            limit + 3.0,
        ));
    }
    sim.run_until(60.0, |_, d| {
        digest.decision(d);
        tally.add(d);
    });
    let mut sim = ClosedLoop::new(lane_following_in(mode), 1, 0, 30.0, limit);
    let mut lead = ScriptedVehicle::constant(0, 2.0 + 1.5 * 30.0 + 5.5, 30.0);
    lead.accel_mps2 = -3.0;
    lead.accel_from_s = 3.0;
    sim.vehicles.push(lead);
    sim.run_until(40.0, |_, d| {
        digest.decision(d);
        tally.add(d);
    });
    let mut sim = ClosedLoop::new(multicruise_in(mode), 2, 1, kmh(60.0), kmh(60.0));
    sim.signals.push(SignalObservation {
        stop_line_s_m: 300.0,
        state: SignalState::Red,
        time_to_change_s: 60.0,
    });
    sim.exit = Some((900.0, 0));
    sim.run_until(50.0, |_, d| {
        digest.decision(d);
        tally.add(d);
    });
    check(mode, "platoon_braking_red", digest, &tally);
}

fn varied_closed_loops(mode: Mode) {
    for (name, mc) in [
        ("varied/multicruise", true),
        ("varied/lane_following", false),
    ] {
        let (mut digest, mut tally) = (Digest::new(), Tally::default());
        for seed in 0..24u64 {
            if mc {
                varied_loop(multicruise_in(mode), seed).run(250, &mut digest, &mut tally);
            } else {
                varied_loop(lane_following_in(mode), seed).run(250, &mut digest, &mut tally);
            }
        }
        assert!(tally.completed > 0 || !mc, "{tally:?}");
        check(mode, name, digest, &tally);
    }
}

fn random_observations(mode: Mode) {
    // Fresh planners per observation, and one planner of each kind fed the sequence in time
    // order (its state machine reacts to whatever it sees).
    let (mut fresh, mut seq) = (Digest::new(), Digest::new());
    let (mut fresh_tally, mut seq_tally) = (Tally::default(), Tally::default());
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let (mut mc, mut lf) = (multicruise_in(mode), lane_following_in(mode));
    for k in 0..1500 {
        let obs = random_observation(&mut rng, 10.0 + 0.1 * k as f64);
        for d in [
            multicruise_in(mode).plan(&obs),
            lane_following_in(mode).plan(&obs),
        ] {
            fresh.decision(&d);
            fresh_tally.add(&d);
        }
        for d in [mc.plan(&obs), lf.plan(&obs)] {
            seq.decision(&d);
            seq_tally.add(&d);
        }
    }
    check(mode, "random/fresh", fresh, &fresh_tally);
    check(mode, "random/sequence", seq, &seq_tally);
}

/// The benchmark's heavy 3-lane observation (benches/tick.rs), over a grid of ego states.
fn heavy_bench_observations(mode: Mode) {
    let veh = |gap_m, v_mps, a_mps2| {
        Some(VehicleObservation {
            gap_m,
            v_mps,
            a_mps2,
            length_m: 4.5,
        })
    };
    let (mut digest, mut tally) = (Digest::new(), Tally::default());
    for (i, v0) in [0.0, 3.0, 12.0, 20.0, 26.0, 28.0, 31.0, 33.0]
        .into_iter()
        .enumerate()
    {
        for a0 in [-2.5, -0.7, 0.0, 0.4, 1.8] {
            let mut o = multicruise_planner::testing::empty_road(3, 1, v0, kmh(112.0));
            o.ego.a_mps2 = a0;
            o.current_lane.lead = veh(48.0, 26.0, -0.3);
            o.current_lane.rear = veh(35.0, 28.5, 0.1);
            let left = o.left_lane.as_mut().unwrap();
            left.lead = veh(70.0, 30.0, 0.2);
            left.rear = veh(52.0, 29.0, 0.0);
            let right = o.right_lane.as_mut().unwrap();
            right.lead = veh(45.0, 24.0, 0.0);
            right.rear = veh(40.0, 25.0, -0.2);
            o.road_preview = curved_graded_preview(o.ego.s_m);
            let mut mc = multicruise_in(mode);
            let mut lf = lane_following_in(mode);
            for t in 0..3 {
                o.time_s = 100.0 + 0.1 * t as f64 + i as f64;
                for d in [mc.plan(&o), lf.plan(&o)] {
                    digest.decision(&d);
                    tally.add(&d);
                }
            }
        }
    }
    check(mode, "heavy", digest, &tally);
}

#[test]
fn paper_scenario_closed_loops_are_unchanged() {
    paper_scenario_closed_loops(Mode::Current);
}

#[test]
fn paper_scenario_closed_loops_with_the_mandatory_yield_off_as_recorded() {
    paper_scenario_closed_loops(Mode::Recorded);
}

#[test]
fn paper_scenario_closed_loops_with_the_mandatory_yield_only_as_recorded() {
    paper_scenario_closed_loops(Mode::MandatoryYield);
}

#[test]
fn varied_closed_loops_are_unchanged() {
    varied_closed_loops(Mode::Current);
}

#[test]
fn varied_closed_loops_with_the_mandatory_yield_off_as_recorded() {
    varied_closed_loops(Mode::Recorded);
}

#[test]
fn varied_closed_loops_with_the_mandatory_yield_only_as_recorded() {
    varied_closed_loops(Mode::MandatoryYield);
}

#[test]
fn random_observations_are_unchanged() {
    random_observations(Mode::Current);
}

#[test]
fn random_observations_with_the_mandatory_yield_off_as_recorded() {
    random_observations(Mode::Recorded);
}

#[test]
fn random_observations_with_the_mandatory_yield_only_as_recorded() {
    random_observations(Mode::MandatoryYield);
}

#[test]
fn heavy_bench_observations_are_unchanged() {
    heavy_bench_observations(Mode::Current);
}

#[test]
fn heavy_bench_observations_with_the_mandatory_yield_off_as_recorded() {
    heavy_bench_observations(Mode::Recorded);
}

#[test]
fn heavy_bench_observations_with_the_mandatory_yield_only_as_recorded() {
    heavy_bench_observations(Mode::MandatoryYield);
}

/// Digest of one decision.
fn digest_of(d: &Decision) -> u64 {
    let mut g = Digest::new();
    g.decision(d);
    g.0
}

/// Whether the recorded planner waited on a blocked mandatory change in this decision (the
/// only case `src/mandatory.rs` changes).
fn blocked_mandatory(d: &Decision) -> bool {
    matches!(
        d.explanation.reason,
        DecisionReason::MandatoryBlocked { .. }
    )
}

/// Whether the ego straddles two lanes in a mandatory change (started, under way, aborting or
/// completing this tick): the stop point holds there too (`src/pipeline.rs`).
fn straddling_mandatory(d: &Decision) -> bool {
    matches!(
        d.lane_change,
        LaneChangeState::Changing {
            mandatory: true,
            ..
        } | LaneChangeState::Aborting { .. }
    ) || d.events.iter().any(|e| {
        matches!(
            e,
            LaneChangeEvent::Completed {
                mandatory: true,
                ..
            }
        )
    })
}

/// Where the mandatory concept may change a decision: a blocked mandatory change, or a
/// mandatory change under way.
fn mandatory_may_differ(d: &Decision) -> bool {
    blocked_mandatory(d) || straddling_mandatory(d)
}

/// The first tick at which two planners fed the same inputs decide differently, with the
/// recorded planner's decision there.
fn first_divergence<P: Planner>(
    mut recorded: VariedLoop<P>,
    mut current: VariedLoop<P>,
    ticks: usize,
) -> Option<(usize, Decision)> {
    (0..ticks).find_map(|k| {
        let (a, b) = (recorded.tick(), current.tick());
        (digest_of(&a) != digest_of(&b)).then_some((k, a))
    })
}

/// Every decision that differs from the recorded planner's differs first where the recorded
/// planner was waiting on a blocked mandatory change; everywhere else the decisions are
/// bit-identical (this is what makes the re-recorded digests trustworthy).
#[test]
fn changes_start_only_at_a_blocked_mandatory_change() {
    use Mode::*;
    // Single observations, fresh planners; and one planner of each kind over the sequence, up
    // to its first divergence.
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let (mut fresh_differing, mut fresh_blocked, mut fresh_straddling) = (0, 0, 0);
    let (mut mc, mut lf) = (
        [multicruise_in(Recorded), multicruise_in(MandatoryYield)],
        [
            lane_following_in(Recorded),
            lane_following_in(MandatoryYield),
        ],
    );
    let (mut mc_diverged, mut lf_diverged) = (None, None);
    for k in 0..1500 {
        let obs = random_observation(&mut rng, 10.0 + 0.1 * k as f64);
        for (old, new) in [
            (
                multicruise_in(Recorded).plan(&obs),
                multicruise_in(MandatoryYield).plan(&obs),
            ),
            (
                lane_following_in(Recorded).plan(&obs),
                lane_following_in(MandatoryYield).plan(&obs),
            ),
        ] {
            fresh_blocked += usize::from(blocked_mandatory(&old));
            if digest_of(&old) != digest_of(&new) {
                assert!(
                    mandatory_may_differ(&old),
                    "observation {k}: {:?}",
                    old.explanation.reason
                );
                if blocked_mandatory(&old) {
                    fresh_differing += 1;
                } else {
                    fresh_straddling += 1;
                }
            }
        }
        if mc_diverged.is_none() {
            let (old, new) = (mc[0].plan(&obs), mc[1].plan(&obs));
            if digest_of(&old) != digest_of(&new) {
                assert!(
                    mandatory_may_differ(&old),
                    "sequence {k}: {:?}",
                    old.explanation.reason
                );
                mc_diverged = Some(k);
            }
        }
        if lf_diverged.is_none() {
            let (old, new) = (lf[0].plan(&obs), lf[1].plan(&obs));
            if digest_of(&old) != digest_of(&new) {
                assert!(
                    mandatory_may_differ(&old),
                    "sequence {k}: {:?}",
                    old.explanation.reason
                );
                lf_diverged = Some(k);
            }
        }
    }
    eprintln!(
        "random/fresh: {fresh_differing} blocked-mandatory decisions of 3000 differ, of \
         {fresh_blocked}, and {fresh_straddling} in a mandatory change under way; \
         random/sequence: first divergence multicruise {mc_diverged:?}, lane-following {lf_diverged:?}"
    );
    // Every recorded blocked-mandatory decision changes: its reason is now `mandatory_yield`;
    // the others that change start a mandatory change (the stop point holds during it).
    assert_eq!(fresh_differing, fresh_blocked);
    assert!(fresh_blocked > 0);
    // The varied closed loops in lock step.
    let mut diverged = Vec::new();
    for seed in 0..24u64 {
        let mc = first_divergence(
            varied_loop(multicruise_in(Recorded), seed),
            varied_loop(multicruise_in(MandatoryYield), seed),
            250,
        );
        let lf = first_divergence(
            varied_loop(lane_following_in(Recorded), seed),
            varied_loop(lane_following_in(MandatoryYield), seed),
            250,
        );
        for (name, first) in [("multicruise", mc), ("lane_following", lf)] {
            if let Some((k, old)) = first {
                assert!(
                    mandatory_may_differ(&old),
                    "varied/{name} seed {seed} tick {k}: {:?}",
                    old.explanation.reason
                );
                diverged.push(format!("{name} seed {seed} from tick {k}"));
            }
        }
    }
    eprintln!("varied loops that changed: {diverged:?}");
}

/// `skipped` decides as `full` does, bit for bit, and lists the same lanes in its explanation
/// but for adjacent lanes that no decision looks at: all of them at ticks where lane selection
/// does not compare lanes, and a lane that may not be entered. Returns whether lanes were
/// skipped at this tick.
fn same_but_unused_lanes(full: &Decision, skipped: &Decision) -> bool {
    assert_eq!(full.time_s.to_bits(), skipped.time_s.to_bits());
    assert_eq!(
        full.accel_cmd_mps2.to_bits(),
        skipped.accel_cmd_mps2.to_bits(),
        "t = {}: {} vs {}",
        full.time_s,
        full.explanation.reason_text,
        skipped.explanation.reason_text
    );
    let kept: Vec<usize> = skipped.explanation.lanes.iter().map(|l| l.lane).collect();
    let missing: Vec<_> = full
        .explanation
        .lanes
        .iter()
        .filter(|l| !kept.contains(&l.lane))
        .collect();
    let all_adjacent_missing = full
        .explanation
        .lanes
        .iter()
        .all(|l| l.role == LaneRole::Current || !kept.contains(&l.lane));
    for l in &missing {
        assert!(
            l.role != LaneRole::Current && (!l.enterable || all_adjacent_missing),
            "t = {}: lane {} ({:?}, enterable {}) skipped",
            full.time_s,
            l.lane,
            l.role,
            l.enterable
        );
    }
    let mut a = serde_json::to_value(full).unwrap();
    let b = serde_json::to_value(skipped).unwrap();
    a["explanation"]["lanes"]
        .as_array_mut()
        .unwrap()
        .retain(|l| kept.contains(&(l["lane"].as_u64().unwrap() as usize)));
    assert_eq!(a, b, "t = {}", full.time_s);
    !missing.is_empty()
}

/// Every decision with the default (adjacent lanes planned only where lane selection compares
/// lanes, and only enterable ones) equals the one with every lane planned at every tick, but
/// for the skipped lanes' entries in the explanation; and lanes are in fact skipped (during
/// changes, in the mandatory branch, lanes that may not be entered): closed loops, where a different decision would also change every later
/// observation, and single observations.
#[test]
fn skipping_unused_lanes_changes_only_their_explanation() {
    // `full` plans every lane at every tick; `skip` is the default.
    let (full, skip) = (
        params(Mode::Current),
        params_skipping_unused_lanes(Mode::Current),
    );
    assert!(full.lane_selection.explain_unused_lanes && !skip.lane_selection.explain_unused_lanes);
    let mc = |p: &PlannerParams| MultiCruise::new(p.clone(), synthetic_fuel_table()).unwrap();
    let (mut ticks, mut skipped) = (0usize, 0usize);
    let mut compare = |a: &Decision, b: &Decision| {
        ticks += 1;
        skipped += usize::from(same_but_unused_lanes(a, b));
    };
    for seed in 0..24u64 {
        let (mut a, mut b) = (varied_loop(mc(&full), seed), varied_loop(mc(&skip), seed));
        for _ in 0..250 {
            compare(&a.tick(), &b.tick());
        }
    }
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let (mut a, mut b) = (mc(&full), mc(&skip));
    for k in 0..1500 {
        let obs = random_observation(&mut rng, 10.0 + 0.1 * k as f64);
        compare(&mc(&full).plan(&obs), &mc(&skip).plan(&obs));
        compare(&a.plan(&obs), &b.plan(&obs));
    }
    let limit = kmh(112.0);
    let run = |p: &PlannerParams| {
        let mut sim = ClosedLoop::new(mc(p), 3, 0, limit, limit);
        sim.vehicles
            .push(ScriptedVehicle::constant(0, 200.0, kmh(70.0)));
        let mut out = Vec::new();
        sim.run_until(80.0, |_, d| out.push(d.clone()));
        out
    };
    let (a, b) = (run(&full), run(&skip));
    assert_eq!(a.len(), b.len());
    a.iter().zip(&b).for_each(|(a, b)| compare(a, b));
    eprintln!("{ticks} decisions compared, {skipped} with the adjacent lanes skipped");
    assert!(
        skipped > 100,
        "{skipped} of {ticks}: the skip is not exercised"
    );
    assert!(
        skipped < ticks,
        "every tick skipped: lane selection is not exercised"
    );
}
