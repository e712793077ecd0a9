//! Test and benchmark helpers (feature `testing`): a synthetic but physically plausible fuel
//! table, scripted observations, and a point-mass closed loop. Not a production default: the
//! bundled fuel table is calibrated from the vehicle FMU.

use crate::Planner;
use crate::decision::Decision;
use crate::fuel_table::FuelTable;
use crate::lane_change::LaneChangeEvent;
use crate::observation::{
    EgoState, LaneObservation, NavigationGoal, Observation, PreviewPoint, RoadKind,
    SignalObservation, VehicleObservation,
};

/// Parameters of the synthetic fuel model
/// `F(v, a) = max(idle, α + β_k·v·max(0, m·a + F_rl(v)))` [g/s], with the reference sedan's
/// EPA road load `F_rl(v) = 113.8 + 1.959·v + 0.3644·v²` [N] and test mass 1644 kg
/// (`/work/shared/reference/README.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticFuelModel {
    /// Idle fuel rate [g/s] (0.14 g/s: the dyno's warm idle).
    pub idle_gps: f64,
    /// Speed-independent part `α` [g/s].
    pub base_gps: f64,
    /// Fuel per unit of positive traction work `β` [g/J]: 1/(η·LHV), η = 0.30, LHV = 43 kJ/g.
    pub per_joule_g: f64,
    /// Extra fuel per traction work above `knee_w` [g/J] (0: linear); a positive value makes
    /// hard acceleration disproportionately expensive (a "steeper" map).
    pub steep_per_joule_g: f64,
    /// Traction power above which `steep_per_joule_g` applies [W].
    pub knee_w: f64,
    /// Vehicle mass [kg].
    pub mass_kg: f64,
}

impl Default for SyntheticFuelModel {
    fn default() -> Self {
        Self {
            idle_gps: 0.14,
            base_gps: 0.10,
            per_joule_g: 1.0 / (0.30 * 43_000.0),
            steep_per_joule_g: 0.0,
            knee_w: 20_000.0,
            mass_kg: 1644.0,
        }
    }
}

impl SyntheticFuelModel {
    /// Road load [N] at `v` [m/s].
    pub fn road_load_n(v_mps: f64) -> f64 {
        113.8 + 1.959 * v_mps + 0.3644 * v_mps * v_mps
    }

    /// Fuel rate [g/s].
    pub fn rate_gps(&self, v_mps: f64, a_mps2: f64) -> f64 {
        let power_w = v_mps * (self.mass_kg * a_mps2 + Self::road_load_n(v_mps)).max(0.0);
        let steep = self.steep_per_joule_g * (power_w - self.knee_w).max(0.0);
        self.idle_gps
            .max(self.base_gps + self.per_joule_g * power_w + steep)
    }

    /// The table on the grid of docs/design.md §5: v 0–45 m/s by 1 m/s, a −4…+3 m/s² by 0.25 m/s².
    pub fn table(&self) -> FuelTable {
        let speeds = (0..=45).map(f64::from).collect();
        let accels = (0..=28).map(|i| -4.0 + 0.25 * f64::from(i)).collect();
        FuelTable::from_fn(speeds, accels, |v, a| self.rate_gps(v, a))
            .expect("synthetic table is valid")
    }
}

/// The default synthetic table.
pub fn synthetic_fuel_table() -> FuelTable {
    SyntheticFuelModel::default().table()
}

/// km/h → m/s.
pub fn kmh(v_kmh: f64) -> f64 {
    v_kmh / 3.6
}

/// A straight, flat road preview from `from_s_m` [m], `length_m` long, sampled every 25 m.
pub fn straight_preview(from_s_m: f64, length_m: f64, speed_limit_mps: f64) -> Vec<PreviewPoint> {
    let n = (length_m / 25.0).ceil() as usize;
    (0..=n)
        .map(|i| PreviewPoint {
            s_m: from_s_m + 25.0 * i as f64,
            speed_limit_mps,
            curvature_per_m: 0.0,
            grade_rad: 0.0,
        })
        .collect()
}

/// A vehicle observation of a 4.5 m car at constant speed.
pub fn car(gap_m: f64, v_mps: f64) -> Option<VehicleObservation> {
    Some(VehicleObservation {
        gap_m,
        v_mps,
        a_mps2: 0.0,
        length_m: 4.5,
    })
}

/// The heavy-traffic benchmark's road preview (benches/tick.rs): every 10 m from 10 m behind
/// `ego_s_m` [m] to 490 m ahead, the limit 112 km/h, curvature `sin(x/120 m)/1500 m` and grade
/// `0.02·cos(x/200 m)` [rad] at `x` m from the first point.
pub fn curved_graded_preview(ego_s_m: f64) -> Vec<PreviewPoint> {
    (0..=50)
        .map(|i| {
            let x = i as f64 * 10.0;
            PreviewPoint {
                s_m: ego_s_m - 10.0 + x,
                speed_limit_mps: kmh(112.0),
                curvature_per_m: 1.0 / 1500.0 * (x / 120.0).sin(),
                grade_rad: 0.02 * (x / 200.0).cos(),
            }
        })
        .collect()
}

/// An observation on a straight, empty `lanes`-lane road at `speed_limit_mps`, ego in `lane` at
/// speed `v_mps`, s = 1000 m, t = 100 s, no navigation deadline. Edit fields to script it.
pub fn empty_road(lanes: usize, lane: usize, v_mps: f64, speed_limit_mps: f64) -> Observation {
    let s = 1000.0;
    Observation {
        time_s: 100.0,
        ego: EgoState {
            s_m: s,
            v_mps,
            a_mps2: 0.0,
            lane,
            length_m: 4.9,
        },
        lane_count: lanes,
        current_lane: LaneObservation::EMPTY,
        left_lane: (lane + 1 < lanes).then_some(LaneObservation::EMPTY),
        right_lane: (lane > 0).then_some(LaneObservation::EMPTY),
        road_preview: straight_preview(s - 25.0, 500.0, speed_limit_mps),
        signals: Vec::new(),
        navigation: None,
        road_kind: RoadKind::Highway,
    }
}

/// A scripted vehicle of the closed loop: constant acceleration `a` from `accel_from_s` on
/// (speed clamped at ≥ 0 and at `max_speed_mps`), constant speed before.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptedVehicle {
    /// Lane index.
    pub lane: usize,
    /// Front-bumper position [m].
    pub s_m: f64,
    /// Speed [m/s].
    pub v_mps: f64,
    /// Length [m].
    pub length_m: f64,
    /// Acceleration once active [m/s²].
    pub accel_mps2: f64,
    /// Time from which `accel_mps2` applies [s].
    pub accel_from_s: f64,
    /// Speed ceiling [m/s].
    pub max_speed_mps: f64,
}

impl ScriptedVehicle {
    /// A 4.5 m car at constant speed.
    pub fn constant(lane: usize, s_m: f64, v_mps: f64) -> Self {
        Self {
            lane,
            s_m,
            v_mps,
            length_m: 4.5,
            accel_mps2: 0.0,
            accel_from_s: f64::INFINITY,
            max_speed_mps: f64::INFINITY,
        }
    }

    fn accel_at(&self, t_s: f64) -> f64 {
        if t_s >= self.accel_from_s {
            self.accel_mps2
        } else {
            0.0
        }
    }
}

/// What the closed loop measured.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopMetrics {
    /// Completed lane changes, in order: (time [s], origin, target).
    pub completed_changes: Vec<(f64, usize, usize)>,
    /// Started lane changes: (time [s], origin, target).
    pub started_changes: Vec<(f64, usize, usize)>,
    /// Aborts: time [s].
    pub aborts: Vec<f64>,
    /// Ticks with the fallback.
    pub fallback_ticks: usize,
    /// Smallest margin `gap − (s0 + τ·v)` to a lead in a lane the ego occupies, over all
    /// 10 ms steps [m] (+∞ if never a lead).
    pub min_headway_margin_m: f64,
    /// Smallest bumper gap to any vehicle in a lane the ego occupies [m].
    pub min_gap_m: f64,
    /// Collisions (overlaps in an occupied lane).
    pub collisions: usize,
    /// Commands outside `[a_min, a_max]` without the fallback flag.
    pub out_of_bounds_commands: usize,
}

/// Ego point mass + scripted vehicles, planner at 10 Hz, integration at 10 ms.
pub struct ClosedLoop<P: Planner> {
    /// The planner under test.
    pub planner: P,
    /// Ego state (lane = origin lane until a change completes).
    pub ego: EgoState,
    /// Other vehicles.
    pub vehicles: Vec<ScriptedVehicle>,
    /// Lanes of the road.
    pub lane_count: usize,
    /// Speed limit [m/s] of the straight, flat road.
    pub speed_limit_mps: f64,
    /// Signals.
    pub signals: Vec<SignalObservation>,
    /// Navigation deadline: (route position [m], lane there).
    pub exit: Option<(f64, usize)>,
    /// The kind of road (default highway).
    pub road_kind: RoadKind,
    /// Sensor range ahead [m].
    pub range_ahead_m: f64,
    /// Sensor range behind [m].
    pub range_behind_m: f64,
    /// 10 ms steps done.
    pub steps: u64,
    /// Measurements.
    pub metrics: LoopMetrics,
    command_mps2: f64,
}

/// Integration step [s].
pub const STEP_S: f64 = 0.01;
/// Steps per planner tick.
pub const STEPS_PER_TICK: u64 = 10;

fn integrate(s: &mut f64, v: &mut f64, a: f64, dt: f64) -> f64 {
    if *v + a * dt < 0.0 {
        // Stops within the step.
        *s += if a < 0.0 { *v * *v / (-2.0 * a) } else { 0.0 };
        let achieved = -*v / dt;
        *v = 0.0;
        achieved
    } else {
        *s += *v * dt + 0.5 * a * dt * dt;
        *v += a * dt;
        a
    }
}

impl<P: Planner> ClosedLoop<P> {
    /// A loop with the ego at `s = 0` in `lane` at `v_mps`.
    pub fn new(
        planner: P,
        lane_count: usize,
        lane: usize,
        v_mps: f64,
        speed_limit_mps: f64,
    ) -> Self {
        Self {
            planner,
            ego: EgoState {
                s_m: 0.0,
                v_mps,
                a_mps2: 0.0,
                lane,
                length_m: 4.9,
            },
            vehicles: Vec::new(),
            lane_count,
            speed_limit_mps,
            signals: Vec::new(),
            road_kind: RoadKind::Highway,
            exit: None,
            range_ahead_m: 250.0,
            range_behind_m: 150.0,
            steps: 0,
            metrics: LoopMetrics {
                min_headway_margin_m: f64::INFINITY,
                min_gap_m: f64::INFINITY,
                ..LoopMetrics::default()
            },
            command_mps2: 0.0,
        }
    }

    /// Simulation time [s].
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * STEP_S
    }

    /// Lanes the ego occupies now (two during a manoeuvre).
    pub fn occupied_lanes(&self) -> Vec<usize> {
        let lat = self.planner.lane_change().lateral(self.time_s());
        let mut lanes = vec![self.ego.lane];
        if let Some(t) = lat.target {
            lanes.push(t);
        }
        if let Some(o) = lat.origin {
            lanes.push(o);
        }
        lanes.sort_unstable();
        lanes.dedup();
        lanes
    }

    fn lane_obs(&self, lane: usize) -> LaneObservation {
        let ego_front = self.ego.s_m;
        let ego_rear = ego_front - self.ego.length_m;
        let ego_centre = ego_front - 0.5 * self.ego.length_m;
        let mut lead: Option<VehicleObservation> = None;
        let mut rear: Option<VehicleObservation> = None;
        for v in self.vehicles.iter().filter(|v| v.lane == lane) {
            let centre = v.s_m - 0.5 * v.length_m;
            let obs = |gap_m| VehicleObservation {
                gap_m,
                v_mps: v.v_mps,
                a_mps2: v.accel_at(self.time_s()),
                length_m: v.length_m,
            };
            if centre >= ego_centre {
                let gap = v.s_m - v.length_m - ego_front;
                if gap <= self.range_ahead_m && lead.is_none_or(|l| gap < l.gap_m) {
                    lead = Some(obs(gap));
                }
            } else {
                let gap = ego_rear - v.s_m;
                if gap <= self.range_behind_m && rear.is_none_or(|r| gap < r.gap_m) {
                    rear = Some(obs(gap));
                }
            }
        }
        LaneObservation {
            enterable: true,
            lead,
            rear,
        }
    }

    /// The observation the planner gets now.
    pub fn observation(&self) -> Observation {
        let lane = self.ego.lane;
        Observation {
            time_s: self.time_s(),
            ego: self.ego,
            lane_count: self.lane_count,
            current_lane: self.lane_obs(lane),
            left_lane: (lane + 1 < self.lane_count).then(|| self.lane_obs(lane + 1)),
            right_lane: (lane > 0).then(|| self.lane_obs(lane - 1)),
            road_preview: straight_preview(self.ego.s_m - 10.0, 600.0, self.speed_limit_mps),
            signals: self.signals.clone(),
            navigation: self.exit.map(|(s, lane)| NavigationGoal {
                distance_m: s - self.ego.s_m,
                lane,
            }),
            road_kind: self.road_kind,
        }
    }

    /// One planner tick and its ten integration steps; returns the decision.
    pub fn tick(&mut self) -> Decision {
        let obs = self.observation();
        let d = self.planner.plan(&obs);
        let lim = &self.planner.params().limits;
        if !d.fallback
            && (d.accel_cmd_mps2 < lim.accel_min_mps2 - 1e-9
                || d.accel_cmd_mps2 > lim.accel_max_mps2 + 1e-9)
        {
            self.metrics.out_of_bounds_commands += 1;
        }
        if d.fallback {
            self.metrics.fallback_ticks += 1;
        }
        for ev in &d.events {
            match *ev {
                LaneChangeEvent::Started { origin, target, .. } => self
                    .metrics
                    .started_changes
                    .push((obs.time_s, origin, target)),
                LaneChangeEvent::Completed { origin, target, .. } => {
                    self.metrics
                        .completed_changes
                        .push((obs.time_s, origin, target));
                    self.ego.lane = target;
                }
                LaneChangeEvent::Aborted { .. } => self.metrics.aborts.push(obs.time_s),
                LaneChangeEvent::AbortCompleted { .. } => {}
            }
        }
        self.command_mps2 = d.accel_cmd_mps2;
        for _ in 0..STEPS_PER_TICK {
            self.step();
        }
        d
    }

    fn step(&mut self) {
        let t = self.time_s();
        let achieved = integrate(
            &mut self.ego.s_m,
            &mut self.ego.v_mps,
            self.command_mps2,
            STEP_S,
        );
        self.ego.a_mps2 = achieved;
        for v in &mut self.vehicles {
            let a = v.accel_at(t);
            integrate(&mut v.s_m, &mut v.v_mps, a, STEP_S);
            v.v_mps = v.v_mps.min(v.max_speed_mps);
        }
        self.steps += 1;
        self.measure();
    }

    fn measure(&mut self) {
        let following = self.planner.params().following.clone();
        let occupied = self.occupied_lanes();
        let ego_front = self.ego.s_m;
        let ego_rear = ego_front - self.ego.length_m;
        for v in self.vehicles.iter().filter(|v| occupied.contains(&v.lane)) {
            let v_rear = v.s_m - v.length_m;
            let gap = if v_rear >= ego_front {
                v_rear - ego_front
            } else if v.s_m <= ego_rear {
                ego_rear - v.s_m
            } else {
                self.metrics.collisions += 1;
                0.0
            };
            self.metrics.min_gap_m = self.metrics.min_gap_m.min(gap);
            // Headway margin to leads in the ego's own (origin) lane.
            if v.lane == self.ego.lane && v_rear >= ego_front {
                let margin = gap - crate::feasibility::min_gap_m(self.ego.v_mps, &following);
                self.metrics.min_headway_margin_m = self.metrics.min_headway_margin_m.min(margin);
            }
        }
    }

    /// Runs ticks until `t_end_s`, calling `on_tick` with each decision.
    pub fn run_until(&mut self, t_end_s: f64, mut on_tick: impl FnMut(&Self, &Decision)) {
        while self.time_s() < t_end_s - 1e-9 {
            let d = self.tick();
            on_tick(self, &d);
        }
    }
}

/// A seeded xorshift64 generator for tests that sweep random inputs (Marsaglia's 13/7/17
/// triple): reproducible, no dependencies, not for anything but test inputs.
#[derive(Debug, Clone)]
pub struct XorShift64 {
    state: u64,
}

impl XorShift64 {
    /// A generator from a non-zero seed (zero stays zero forever).
    pub fn new(seed: u64) -> Self {
        assert_ne!(seed, 0, "xorshift64 needs a non-zero seed");
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        self.state
    }

    /// The next 64 random bits as an f64 (any value: NaN, infinities, subnormals included).
    pub fn next_f64_bits(&mut self) -> f64 {
        f64::from_bits(self.next_u64())
    }

    /// A uniform value in `[lo, hi)` from the next draw's 53 high bits.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}
