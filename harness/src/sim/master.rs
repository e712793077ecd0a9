//! The co-simulation master (ARCHITECTURE.md, "One run"): one fixed-step, multi-rate loop.
//!
//! ```text
//!  every FMU step h_fmu (10 ms)                     every planner tick h_plan (100 ms)
//!  ┌──────────────────────────────────────┐         ┌────────────────────────────────────┐
//!  │ 1 read FMU outputs → ego (s, v, a)   │────────►│ 2a advance traffic to t (IDM/MOBIL)│
//!  │ 3 ego lateral motion (quintic, yaw)  │         │ 2b observe: lanes, preview, D_NAV  │
//!  │ 4 safety (oriented boxes, gap, TTC)  │◄────────│ 2c planner → accel command, lanes  │
//!  │ 5 set accel demand + grade; doStep   │         └────────────────────────────────────┘
//!  └──────────────────────────────────────┘   command held between ticks
//! ```
//! Everything is recorded to MCAP as it happens; the run ends at the destination, on a
//! collision, on an FMU error or at the time-out, and always returns its figures.

use std::collections::BTreeMap;

use multicruise_planner::{LaneChangeEvent, LaneChangeState, Planner};
use multicruise_world::{Ego, SegmentKind, VehicleKind, World};

use super::actuator::Actuator;
use super::by_kind::BySegmentKind;
use super::ego_json::{write_ego_state, write_fmu_outputs};
use super::events::Events;
use super::invariants::{
    Violation, check_finite, check_on_route, check_signals, check_start, check_step,
};
use super::lateral::{ego_lateral, yaw_rad};
use super::messages::*;
use super::observe::{EgoKinematics, observe};
use super::odometer::Odometer;
use super::params::{CoSimParams, RecordRange};
use super::pose::RoadPose;
use super::safety::{Footprint, SafetyMonitor};
use super::scene_json::write_scene;
use super::traffic_snapshot::TrafficSnapshot;
use crate::fmu::pedal_driver::PedalDriverParams;
use crate::fmu::{FmuError, Signal, VehicleModel};
use crate::recorder::{RecordError, Recorder};

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Fmu(#[from] FmuError),
    #[error(transparent)]
    Record(#[from] RecordError),
    #[error("traffic: {0}")]
    World(#[from] multicruise_world::WorldError),
    #[error("collision at t = {time_s:.2} s with vehicle {other} at s = {s_m:.1} m")]
    Collision { time_s: f64, other: u64, s_m: f64 },
    #[error(
        "the ego did not reach the destination ({route_m:.0} m) within {limit_s:.0} s (at s = {s_m:.0} m)"
    )]
    Timeout {
        limit_s: f64,
        s_m: f64,
        route_m: f64,
    },
    #[error("bad co-simulation parameters: {0}")]
    Params(String),
    /// A run invariant broke (off the route, a missed exit, a red light, an implausible FMU
    /// output, a wrong start): see [`super::invariants`].
    #[error(transparent)]
    Invariant(#[from] Violation),
    #[error("interrupted by {signal} at t = {time_s:.2} s")]
    Interrupted { signal: String, time_s: f64 },
}

/// Counters and figures of a run, complete whether or not it finished.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunFigures {
    /// Simulated time [s].
    pub sim_time_s: f64,
    /// Time the ego's front bumper reached the destination [s], if it did.
    pub travel_time_s: Option<f64>,
    /// Distance driven [m] (FMU output `distance` if mapped, else the integral of speed).
    pub distance_m: f64,
    /// Fuel from the FMU's cumulative `fuel_mass` output [g] (`None` when unmapped).
    pub fuel_mass_g: Option<f64>,
    /// Fuel as the harness's trapezoidal integral of `fuel_rate` [g].
    pub fuel_rate_integral_g: f64,
    /// Energy dissipated by the friction brakes, ∫ brake_force · v dt [J] (`None` when the
    /// FMU's `brake_force` is not mapped).
    pub brake_energy_j: Option<f64>,
    /// Speed at the start and at the end [m/s].
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
    pub lane_changes: u32,
    pub mandatory_lane_changes: u32,
    pub aborted_lane_changes: u32,
    /// Shortest time from the end of one lane change to the start of the next [s].
    pub min_time_between_lane_changes_s: Option<f64>,
    /// Fuel, time and lane changes per segment kind (highway alone, …).
    pub by_segment_kind: BySegmentKind,
    pub fallback_ticks: u64,
    pub planner_ticks: u64,
    pub collisions: Vec<super::safety::Collision>,
    /// Stop lines the ego's front bumper crossed while their signal was red (a safety event:
    /// the run goes on to the end so that every crossing is counted, and then fails with the
    /// first one).
    pub red_lights_run: u32,
    pub min_gap_m: Option<f64>,
    pub min_ttc_s: Option<f64>,
    /// Messages written per MCAP topic.
    pub message_counts: BTreeMap<String, u64>,
}

/// Everything a run needs besides its recorder.
pub struct CoSimulation<'a> {
    pub params: CoSimParams,
    pub world: World,
    pub planner: Box<dyn Planner + Send>,
    pub model: &'a mut dyn VehicleModel,
    pub pedal: PedalDriverParams,
}

/// The ego's lane between lane changes and the end of its last change.
struct LaneTrack {
    lane: u8,
    last_change_end_s: Option<f64>,
    /// Segment kind where the lane change in progress started.
    change_kind: Option<SegmentKind>,
}

/// When the sparse channels (`/traffic`, `/scene`) are next due [s].
#[derive(Default)]
struct LogSchedule {
    next_traffic_s: f64,
    next_scene_s: f64,
}

impl LogSchedule {
    /// Whether a message due at `*next` is due at `t`; if so, the next one is `period_s` on.
    fn due(next: &mut f64, t: f64, period_s: f64) -> bool {
        let due = t + 1e-9 >= *next;
        if due {
            *next = t + period_s;
        }
        due
    }
}

impl CoSimulation<'_> {
    /// Runs to the destination; `progress` is told the ego's position [m] once per tick.
    /// The figures are returned with the error when the run fails.
    pub fn run(
        mut self,
        rec: &mut Recorder,
        progress: &mut dyn FnMut(f64, f64),
    ) -> (RunFigures, Option<RunError>) {
        let mut fig = RunFigures::default();
        let ch = match RunChannels::add(rec, self.params.record) {
            Ok(ch) => ch,
            Err(e) => return (fig, Some(e.into())),
        };
        let result = self.run_inner(rec, &ch, &mut fig, progress);
        let error = result.err();
        if let Some(e) = &error {
            let kind = if matches!(e, RunError::Collision { .. }) {
                "collision"
            } else {
                "error"
            };
            let _ = Events::new(ch.events).emit(rec, fig.sim_time_s, kind, e.to_string());
        }
        fig.message_counts = rec.message_counts().clone();
        (fig, error)
    }

    /// The loop of the module figure: steps 1–5 every FMU step, step 2 every planner tick.
    fn run_inner(
        &mut self,
        rec: &mut Recorder,
        ch: &RunChannels,
        fig: &mut RunFigures,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<(), RunError> {
        let p = self.params.clone();
        let steps_per_tick = u64::from(p.steps_per_tick().map_err(RunError::Params)?);
        let h = p.fmu_step_s;
        let route_m = self.world.route_length_m();
        let limit_s = 120.0 + p.timeout_s_per_km * route_m / 1000.0;
        let events = Events::new(ch.events);
        let mut actuator = Actuator::new(self.model, self.pedal);
        let mut safety = SafetyMonitor::default();
        let mut lanes = LaneTrack {
            lane: self.world.map().ego_start.lane,
            last_change_end_s: None,
            change_kind: None,
        };
        let mut odometer = Odometer::start(self.model)?;
        fig.start_speed_mps = odometer.start_speed_mps();
        check_start(self.world.map(), fig.start_speed_mps, &p.plausibility)?;
        let mut s_prev_m = self.world.map().ego_start.s_m;
        let mut first_red_light: Option<Violation> = None;
        let (mut accel_cmd, mut logs) = (0.0, LogSchedule::default());
        let mut traffic = TrafficSnapshot::default();
        let start = format!(
            "{} on {} ({} m)",
            self.planner.protocol().as_str(),
            self.world.map().name,
            route_m.round()
        );
        events.emit(rec, 0.0, "start", start)?;

        for k in 0u64.. {
            let t = k as f64 * h;
            fig.sim_time_s = t;
            // 1. FMU outputs → ego longitudinal state.
            let ego = self.ego_kinematics(&odometer, &lanes, h, fig)?;
            if ego.s_m >= route_m {
                fig.travel_time_s = Some(t);
                events.emit(
                    rec,
                    t,
                    "arrived",
                    format!("destination reached after {t:.1} s"),
                )?;
                break;
            }
            if t > limit_s {
                return Err(RunError::Timeout {
                    limit_s,
                    s_m: ego.s_m,
                    route_m,
                });
            }
            // 2. Planner tick: traffic to t, observation, decision.
            if k % steps_per_tick == 0 {
                if let Some(sig) = crate::supervise::signals::requested() {
                    return Err(RunError::Interrupted {
                        signal: crate::supervise::signals::name(sig),
                        time_s: t,
                    });
                }
                accel_cmd = self.planner_tick(k, t, &ego, &mut lanes, fig, rec, ch)?;
                traffic.recapture(&self.world);
                self.log_sparse(rec, ch, t, &ego, &mut logs)?;
                progress(ego.s_m, route_m);
            }
            // 3. Ego lateral motion from the lane-change state.
            let lat = self.planner.lane_change().lateral(t);
            let (lateral_m, lateral_rate) =
                ego_lateral(&lat, usize::from(lanes.lane), self.world.map().lane_width_m);
            let pose = RoadPose::new(ego.s_m, lateral_m, yaw_rad(lateral_rate, ego.v_mps));
            check_on_route(self.world.map(), t, pose.front_m(), pose.lateral_m())?;
            if let Err(red) = check_signals(self.world.map(), t, s_prev_m, ego.s_m, ego.v_mps) {
                fig.red_lights_run += 1;
                events.emit(rec, t, "red_light", red.to_string())?;
                first_red_light.get_or_insert(red);
            }
            s_prev_m = ego.s_m;
            // 4. Safety monitor: traffic extrapolated from the last tick at constant speed.
            let since_tick_s = (k % steps_per_tick) as f64 * h;
            self.check_safety(&mut safety, t, &ego, &pose, &mut traffic, since_tick_s, fig)?;
            // 5. FMU inputs and doStep.
            let road = self.world.road_at(ego.s_m);
            actuator.apply(self.model, accel_cmd, road.grade_rad, h)?;
            let state = EgoStateMsg {
                time_s: t,
                s_m: pose.front_m(),
                v_mps: ego.v_mps,
                a_mps2: ego.a_mps2,
                accel_cmd_mps2: accel_cmd,
                lane: ego.lane,
                target_lane: ego.target_lane,
                lateral_m: pose.lateral_m(),
                yaw_rad: pose.yaw_rad(),
                grade_rad: road.grade_rad,
                speed_limit_mps: road.speed_limit_mps,
            };
            rec.write_json_with(ch.ego_state, t, |out, digits| {
                write_ego_state(out, &state, digits)
            })?;
            let fuel_before_g = fuel_so_far_g(fig);
            self.model.do_step(t, h)?;
            let t1 = (k + 1) as f64 * h;
            let outputs = odometer.after_step(self.model, ego.v_mps, t1, h, fig)?;
            let kind = self.world.map().segment_at(ego.s_m).kind;
            fig.by_segment_kind
                .add_step(kind, fuel_so_far_g(fig) - fuel_before_g, h);
            check_step(&outputs, &p.plausibility, &|s| self.variable_of(s))?;
            self.log_fmu(rec, ch, t1)?;
        }
        fig.collisions = safety.collisions.clone();
        self.model.terminate()?;
        match first_red_light {
            Some(red) => Err(red.into()),
            None => Ok(()),
        }
    }

    /// Step 1: the ego's position, speed, acceleration and lanes from the FMU outputs.
    fn ego_kinematics(
        &self,
        odometer: &Odometer,
        lanes: &LaneTrack,
        h: f64,
        fig: &mut RunFigures,
    ) -> Result<EgoKinematics, RunError> {
        let v = self.model.output(Signal::VehicleSpeed)?;
        let a = odometer.accel_mps2(self.model, v, h)?;
        let driven_m = odometer.driven_m(self.model)?;
        fig.distance_m = driven_m;
        fig.end_speed_mps = v;
        let (lane, target_lane) = match self.planner.lane_change().state() {
            LaneChangeState::Idle => (lanes.lane, None),
            LaneChangeState::Changing { origin, target, .. }
            | LaneChangeState::Aborting { origin, target, .. } => {
                (origin as u8, Some(target as u8))
            }
        };
        Ok(EgoKinematics {
            s_m: self.world.map().ego_start.s_m + driven_m,
            v_mps: v,
            a_mps2: a,
            lane,
            target_lane,
        })
    }

    /// Step 2 (k-th FMU step, a planner tick): traffic to `t`, observation, decision, and
    /// the decision's log and events. Returns the acceleration command [m/s²].
    #[allow(clippy::too_many_arguments)]
    fn planner_tick(
        &mut self,
        k: u64,
        t: f64,
        ego: &EgoKinematics,
        lanes: &mut LaneTrack,
        fig: &mut RunFigures,
        rec: &mut Recorder,
        ch: &RunChannels,
    ) -> Result<f64, RunError> {
        let p = &self.params;
        if k > 0 {
            self.world.step(p.plan_step_s, Some(&world_ego(ego, p)))?;
        }
        let obs = observe(&self.world, ego, p);
        let d = self.planner.plan(&obs);
        fig.planner_ticks += 1;
        if d.fallback {
            fig.fallback_ticks += 1;
            let text = "no feasible candidate: emergency braking".to_owned();
            Events::new(ch.events).emit(rec, t, "fallback", text)?;
        }
        let kind = self.world.map().segment_at(ego.s_m).kind;
        for ev in &d.events {
            self.on_lane_change_event(ev, t, kind, lanes, fig, rec, ch)?;
        }
        rec.write(ch.ego_plan, t, &d)?;
        Ok(d.accel_cmd_mps2)
    }

    /// `/traffic` and `/scene`, each at its own period.
    fn log_sparse(
        &self,
        rec: &mut Recorder,
        ch: &RunChannels,
        t: f64,
        ego: &EgoKinematics,
        logs: &mut LogSchedule,
    ) -> Result<(), RunError> {
        let r = self.params.record.rates();
        if let Some(period_s) = r.traffic_period_s {
            if LogSchedule::due(&mut logs.next_traffic_s, t, period_s) {
                self.log_traffic(rec, ch, t, ego, r.traffic_range)?;
            }
        }
        if let Some(period_s) = r.scene_period_s {
            if LogSchedule::due(&mut logs.next_scene_s, t, period_s) {
                self.log_scene(rec, ch, t, ego, r.scene_range)?;
            }
        }
        Ok(())
    }

    /// Step 4: the ego's rectangle at `pose` against the traffic; a collision ends the run.
    #[allow(clippy::too_many_arguments)]
    fn check_safety(
        &self,
        safety: &mut SafetyMonitor,
        t: f64,
        ego: &EgoKinematics,
        pose: &RoadPose,
        traffic: &mut TrafficSnapshot,
        since_tick_s: f64,
        fig: &mut RunFigures,
    ) -> Result<(), RunError> {
        let p = &self.params;
        let ego_box = Footprint {
            pose: *pose,
            length_m: p.ego_length_m,
            width_m: p.ego_width_m,
            v_mps: ego.v_mps,
        };
        // Only the vehicles that can change the figures (the same figures as all of them).
        let window = safety.fronts_that_matter_m(&ego_box, traffic.bounds());
        let near = traffic.extrapolated_within(&self.world, since_tick_s, window);
        if safety.check(t, &ego_box, near) {
            let c = safety.collisions.last().cloned().expect("just recorded");
            fig.collisions = safety.collisions.clone();
            return Err(RunError::Collision {
                time_s: c.time_s,
                other: c.other_vehicle,
                s_m: c.ego_s_m,
            });
        }
        fig.min_gap_m = safety.min_gap_m.is_finite().then_some(safety.min_gap_m);
        fig.min_ttc_s = safety.min_ttc_s.is_finite().then_some(safety.min_ttc_s);
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn on_lane_change_event(
        &mut self,
        ev: &LaneChangeEvent,
        t: f64,
        kind: SegmentKind,
        lanes: &mut LaneTrack,
        fig: &mut RunFigures,
        rec: &mut Recorder,
        ch: &RunChannels,
    ) -> Result<(), RunError> {
        let (kind, text) = match *ev {
            LaneChangeEvent::Started {
                origin,
                target,
                mandatory,
            } => {
                if let Some(end) = lanes.last_change_end_s {
                    let gap = t - end;
                    fig.min_time_between_lane_changes_s = Some(
                        fig.min_time_between_lane_changes_s
                            .map_or(gap, |m| m.min(gap)),
                    );
                }
                lanes.change_kind = Some(kind);
                let why = if mandatory {
                    "mandatory"
                } else {
                    "discretionary"
                };
                (
                    "lane_change_started",
                    format!("{why} lane change {origin} → {target}"),
                )
            }
            LaneChangeEvent::Completed {
                origin,
                target,
                mandatory,
            } => {
                lanes.lane = target as u8;
                lanes.last_change_end_s = Some(t);
                fig.lane_changes += 1;
                if mandatory {
                    fig.mandatory_lane_changes += 1;
                }
                let started_on = lanes.change_kind.take().unwrap_or(kind);
                fig.by_segment_kind.add_lane_change(started_on, mandatory);
                (
                    "lane_change_completed",
                    format!("lane change {origin} → {target} completed"),
                )
            }
            LaneChangeEvent::Aborted {
                origin,
                target,
                progress,
                ..
            } => {
                fig.aborted_lane_changes += 1;
                (
                    "lane_change_aborted",
                    format!(
                        "lane change {origin} → {target} aborted at {:.0} %",
                        progress * 100.0
                    ),
                )
            }
            LaneChangeEvent::AbortCompleted { origin, .. } => {
                lanes.lane = origin as u8;
                lanes.change_kind = None;
                lanes.last_change_end_s = Some(t);
                (
                    "lane_change_abort_completed",
                    format!("back in lane {origin}"),
                )
            }
        };
        let data = serde_json::to_value(ev).unwrap_or(serde_json::Value::Null);
        Events::new(ch.events).emit_with(rec, t, kind, text, data)?;
        Ok(())
    }

    /// The FMU variable bound to harness signal `s`, as `variable (signal)`.
    fn variable_of(&self, s: Signal) -> String {
        match self.model.mapping().get(s) {
            Some(r) => format!("{} ({})", r.variable, s.name()),
            None => s.name().to_owned(),
        }
    }

    /// `/ego/fmu`: every mapped output, each checked to be finite (at every step; the message
    /// is built only when the channel's decimation records it).
    fn log_fmu(&self, rec: &mut Recorder, ch: &RunChannels, t: f64) -> Result<(), RunError> {
        let due = rec.is_due(ch.ego_fmu, t);
        let mut signals = BTreeMap::new();
        for s in &self.model.mapping().signals {
            if s.signal.direction() == crate::fmu::signal::Direction::Output {
                let value = self.model.output(s.signal)?;
                if !value.is_finite() {
                    check_finite(t, &self.variable_of(s.signal), value)?;
                }
                if due {
                    signals.insert(s.signal.name(), value);
                }
            }
        }
        if due {
            let msg = FmuOutputsMsg { time_s: t, signals };
            rec.write_json_with(ch.ego_fmu, t, |out, digits| {
                write_fmu_outputs(out, &msg, digits)
            })?;
        }
        Ok(())
    }

    /// `/traffic`: the vehicles in `range` of the ego, at full precision.
    fn log_traffic(
        &self,
        rec: &mut Recorder,
        ch: &RunChannels,
        t: f64,
        ego: &EgoKinematics,
        range: RecordRange,
    ) -> Result<(), RunError> {
        let p = &self.params;
        let kind_name = |k: VehicleKind| match k {
            VehicleKind::Car => "car",
            VehicleKind::Truck => "truck",
            VehicleKind::Ego => "ego",
        };
        let vehicles = self
            .world
            .vehicles_with_front(|s_m| {
                range.contains(s_m - ego.s_m, p.sensor_behind_m, p.sensor_ahead_m)
            })
            .map(|v| TrafficVehicleMsg {
                id: v.id.0,
                kind: kind_name(v.kind),
                lane: v.lane,
                s_m: v.s_m,
                lateral_m: v.lateral_m,
                v_mps: v.v_mps,
                a_mps2: v.a_mps2,
            })
            .collect();
        rec.write(
            ch.traffic,
            t,
            &TrafficMsg {
                time_s: t,
                vehicles,
            },
        )?;
        Ok(())
    }

    fn log_scene(
        &self,
        rec: &mut Recorder,
        ch: &RunChannels,
        t: f64,
        ego: &EgoKinematics,
        range: RecordRange,
    ) -> Result<(), RunError> {
        // The 3D scene: ego and nearby traffic as boxes (entities replaced every update).
        let p = &self.params;
        let stamp = FoxTime::from_s(t);
        let zero = FoxTime { sec: 0, nsec: 0 };
        let lat = self.planner.lane_change().lateral(t);
        let w = self.world.map().lane_width_m;
        // At a tick the scene is drawn before a lane change completed by this decision
        // moves the ego's lane: the idle lane is the one observed (`ego.lane`).
        let (ego_y, _) = ego_lateral(&lat, usize::from(ego.lane), w);
        let mut cubes = vec![vehicle_cube(
            ego.s_m,
            p.ego_length_m,
            ego_y,
            p.ego_width_m,
            0.0,
            EGO_COLOR,
        )];
        let lanes_here = f64::from(self.world.road_at(ego.s_m).lanes);
        let (behind_m, ahead_m) = range.extent_m(p.sensor_behind_m, p.sensor_ahead_m);
        let (behind_m, ahead_m) = (behind_m.min(1000.0), ahead_m.min(1000.0));
        cubes.push(Cube {
            pose: Pose {
                position: Vec3 {
                    x: round_cm(ego.s_m + 0.5 * (ahead_m - behind_m)),
                    y: 0.5 * lanes_here * w,
                    z: -0.05,
                },
                orientation: Quat::yaw(0.0),
            },
            size: Vec3 {
                x: behind_m + ahead_m,
                y: lanes_here * w,
                z: 0.1,
            },
            color: ROAD_COLOR,
        });
        for v in self.world.vehicles_with_front(|s_m| {
            range.contains(s_m - ego.s_m, p.sensor_behind_m, p.sensor_ahead_m)
        }) {
            let color = if v.scripted {
                SCRIPTED_COLOR
            } else if v.kind == VehicleKind::Truck {
                TRUCK_COLOR
            } else {
                CAR_COLOR
            };
            cubes.push(vehicle_cube(
                v.s_m,
                v.length_m,
                v.lateral_m,
                v.width_m,
                0.0,
                color,
            ));
        }
        let scene = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![SceneEntity {
                timestamp: stamp,
                frame_id: "road",
                id: "world".into(),
                lifetime: zero,
                frame_locked: false,
                metadata: Vec::new(),
                cubes,
                unused: UnusedPrimitives::default(),
            }],
        };
        rec.write_json_with(ch.scene, t, |out, digits| write_scene(out, &scene, digits))?;
        Ok(())
    }
}

/// Fuel burnt so far [g], as the summary counts it: the FMU's `fuel_mass` where mapped, else
/// the integral of `fuel_rate`.
fn fuel_so_far_g(fig: &RunFigures) -> f64 {
    fig.fuel_mass_g.unwrap_or(fig.fuel_rate_integral_g)
}

fn world_ego(e: &EgoKinematics, p: &CoSimParams) -> Ego {
    Ego {
        s_m: e.s_m,
        v_mps: e.v_mps.max(0.0),
        a_mps2: e.a_mps2,
        lane: e.lane,
        target_lane: e.target_lane,
        length_m: p.ego_length_m,
        width_m: p.ego_width_m,
    }
}
