//! The co-simulation master (DESIGN §3): one fixed-step, multi-rate loop.
//!
//! ```text
//!  every FMU step h_fmu (10 ms)                     every planner tick h_plan (100 ms)
//!  ┌──────────────────────────────────────┐         ┌────────────────────────────────────┐
//!  │ 1 read FMU outputs → ego (s, v, a)   │────────►│ 2a advance traffic to t (IDM/MOBIL)│
//!  │ 3 ego lateral motion (quintic, yaw)  │         │ 2b observe: lanes, preview, D_NAV  │
//!  │ 4 safety monitor (boxes, gap, TTC)   │◄────────│ 2c planner → accel command, lanes  │
//!  │ 5 set accel demand + grade; doStep   │         └────────────────────────────────────┘
//!  └──────────────────────────────────────┘   command held between ticks
//! ```
//! Everything is recorded to MCAP as it happens; the run ends at the destination, on a
//! collision, on an FMU error or at the time-out, and always returns its figures.

use std::collections::BTreeMap;

use multicruise_planner::{LaneChangeEvent, LaneChangeState, Planner};
use multicruise_world::{Ego, VehicleKind, World};

use super::actuator::Actuator;
use super::lateral::yaw_rad;
use super::messages::*;
use super::observe::{EgoKinematics, observe};
use super::params::CoSimParams;
use super::safety::{Footprint, SafetyMonitor};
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
    /// Speed at the start and at the end [m/s].
    pub start_speed_mps: f64,
    pub end_speed_mps: f64,
    pub lane_changes: u32,
    pub mandatory_lane_changes: u32,
    pub aborted_lane_changes: u32,
    /// Shortest time from the end of one lane change to the start of the next [s].
    pub min_time_between_lane_changes_s: Option<f64>,
    pub fallback_ticks: u64,
    pub planner_ticks: u64,
    pub collisions: Vec<super::safety::Collision>,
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

struct LaneTrack {
    lane: u8,
    last_change_end_s: Option<f64>,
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
        let ch = match RunChannels::add(rec) {
            Ok(ch) => ch,
            Err(e) => return (fig, Some(e.into())),
        };
        let result = self.run_inner(rec, &ch, &mut fig, progress);
        let error = result.err();
        if let Some(e) = &error {
            {
                let _ = rec.write(
                    ch.events,
                    fig.sim_time_s,
                    &EventMsg {
                        time_s: fig.sim_time_s,
                        kind: if matches!(e, RunError::Collision { .. }) {
                            "collision"
                        } else {
                            "error"
                        },
                        text: e.to_string(),
                        data: serde_json::Value::Null,
                    },
                );
            }
        }
        fig.message_counts = rec.message_counts().clone();
        (fig, error)
    }

    fn run_inner(
        &mut self,
        rec: &mut Recorder,
        ch: &RunChannels,
        fig: &mut RunFigures,
        progress: &mut dyn FnMut(f64, f64),
    ) -> Result<(), RunError> {
        let ch = *ch;
        let p = self.params.clone();
        let steps_per_tick = p.steps_per_tick().map_err(RunError::Params)?;
        let h = p.fmu_step_s;
        let route_m = self.world.route_length_m();
        let start = self.world.map().ego_start;
        let limit_s = 120.0 + p.timeout_s_per_km * route_m / 1000.0;
        let lane_width = self.world.map().lane_width_m;
        let centre = |lane: u8| (f64::from(lane) + 0.5) * lane_width;

        let mut actuator = Actuator::new(self.model, self.pedal);
        let mut safety = SafetyMonitor::default();
        let mut lanes = LaneTrack {
            lane: start.lane,
            last_change_end_s: None,
        };
        let has_distance = self.model.has(Signal::Distance);
        let has_fuel_mass = self.model.has(Signal::FuelMass);
        let fuel_mass_0 = if has_fuel_mass {
            self.model.output(Signal::FuelMass)?
        } else {
            0.0
        };
        let mut fuel_rate_prev = self.model.output(Signal::FuelRate)?;
        let mut s_integral = 0.0;
        let mut v_prev = self.model.output(Signal::VehicleSpeed)?;
        fig.start_speed_mps = v_prev;
        let mut accel_cmd = 0.0;
        let mut next_traffic_log_s = 0.0;
        let mut next_scene_s = 0.0;
        let mut traffic_snapshot: Vec<(u64, Footprint)> = Vec::new();

        rec.write(
            ch.events,
            0.0,
            &EventMsg {
                time_s: 0.0,
                kind: "start",
                text: format!(
                    "{} on {} ({} m)",
                    self.planner.protocol_name(),
                    self.world.map().name,
                    route_m.round()
                ),
                data: serde_json::Value::Null,
            },
        )?;

        let mut k: u64 = 0;
        loop {
            let t = k as f64 * h;
            fig.sim_time_s = t;

            // 1. FMU outputs → ego longitudinal state.
            let v = self.model.output(Signal::VehicleSpeed)?;
            let a = if self.model.has(Signal::VehicleAccel) {
                self.model.output(Signal::VehicleAccel)?
            } else {
                (v - v_prev) / h
            };
            let driven_m = if has_distance {
                self.model.output(Signal::Distance)?
            } else {
                s_integral
            };
            let s = start.s_m + driven_m;
            fig.distance_m = driven_m;
            fig.end_speed_mps = v;
            if s >= route_m {
                fig.travel_time_s = Some(t);
                rec.write(
                    ch.events,
                    t,
                    &EventMsg {
                        time_s: t,
                        kind: "arrived",
                        text: format!("destination reached after {t:.1} s"),
                        data: serde_json::Value::Null,
                    },
                )?;
                break;
            }
            if t > limit_s {
                return Err(RunError::Timeout {
                    limit_s,
                    s_m: s,
                    route_m,
                });
            }
            let (lane, target_lane) = match self.planner.lane_change().state() {
                LaneChangeState::Idle => (lanes.lane, None),
                LaneChangeState::Changing { origin, target, .. }
                | LaneChangeState::Aborting { origin, target, .. } => {
                    (origin as u8, Some(target as u8))
                }
            };
            let ego = EgoKinematics {
                s_m: s,
                v_mps: v,
                a_mps2: a,
                lane,
                target_lane,
            };

            // 2. Planner tick: traffic to t, observation, decision.
            if k % u64::from(steps_per_tick) == 0 {
                if let Some(sig) = crate::supervise::signals::requested() {
                    return Err(RunError::Interrupted {
                        signal: crate::supervise::signals::name(sig),
                        time_s: t,
                    });
                }
                if k > 0 {
                    self.world.step(p.plan_step_s, Some(&world_ego(&ego, &p)))?;
                }
                let obs = observe(&self.world, &ego, &p);
                let d = self.planner.plan(&obs);
                accel_cmd = d.accel_cmd_mps2;
                fig.planner_ticks += 1;
                if d.fallback {
                    fig.fallback_ticks += 1;
                    rec.write(
                        ch.events,
                        t,
                        &EventMsg {
                            time_s: t,
                            kind: "fallback",
                            text: "no feasible candidate: emergency braking".into(),
                            data: serde_json::Value::Null,
                        },
                    )?;
                }
                for ev in &d.events {
                    self.on_lane_change_event(ev, t, &mut lanes, fig, rec, &ch)?;
                }
                rec.write(ch.ego_plan, t, &d)?;
                traffic_snapshot = self
                    .world
                    .vehicles()
                    .map(|tv| {
                        (
                            u64::from(tv.id.0),
                            Footprint {
                                front_m: tv.s_m,
                                length_m: tv.length_m,
                                y_m: tv.lateral_m,
                                width_m: tv.width_m,
                                v_mps: tv.v_mps,
                            },
                        )
                    })
                    .collect();
                if t + 1e-9 >= next_traffic_log_s {
                    next_traffic_log_s = t + p.traffic_log_period_s;
                    self.log_traffic(rec, &ch, t)?;
                }
                if t + 1e-9 >= next_scene_s {
                    next_scene_s = t + p.scene_period_s;
                    self.log_scene(rec, &ch, t, &ego)?;
                }
                progress(s, route_m);
            }

            // 3. Ego lateral motion from the lane-change state.
            let lat = self.planner.lane_change().lateral(t);
            let (lateral_m, lateral_rate) = match (lat.origin, lat.target) {
                (Some(o), Some(tg)) => {
                    let (yo, yt) = (centre(o as u8), centre(tg as u8));
                    (yo + lat.fraction * (yt - yo), lat.rate_per_s * (yt - yo))
                }
                _ => (centre(lanes.lane), 0.0),
            };
            let yaw = yaw_rad(lateral_rate, v);

            // 4. Safety monitor: traffic extrapolated from the last tick at constant speed.
            let since_tick = (k % u64::from(steps_per_tick)) as f64 * h;
            let ego_box = Footprint {
                front_m: s,
                length_m: p.ego_length_m,
                y_m: lateral_m,
                width_m: p.ego_width_m,
                v_mps: v,
            };
            let moved: Vec<(u64, Footprint)> = traffic_snapshot
                .iter()
                .map(|(id, f)| {
                    (
                        *id,
                        Footprint {
                            front_m: f.front_m + f.v_mps * since_tick,
                            ..*f
                        },
                    )
                })
                .collect();
            if safety.check(t, &ego_box, moved.iter().map(|(id, f)| (*id, f))) {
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

            // 5. FMU inputs and doStep.
            let road = self.world.road_at(s);
            actuator.apply(self.model, accel_cmd, road.grade_rad, h)?;
            rec.write(
                ch.ego_state,
                t,
                &EgoStateMsg {
                    time_s: t,
                    s_m: s,
                    v_mps: v,
                    a_mps2: a,
                    accel_cmd_mps2: accel_cmd,
                    lane,
                    target_lane,
                    lateral_m,
                    yaw_rad: yaw,
                    grade_rad: road.grade_rad,
                    speed_limit_mps: road.speed_limit_mps,
                },
            )?;
            self.model.do_step(t, h)?;
            k += 1;
            let t1 = k as f64 * h;
            let fuel_rate = self.model.output(Signal::FuelRate)?;
            fig.fuel_rate_integral_g += 0.5 * (fuel_rate + fuel_rate_prev) * h;
            fuel_rate_prev = fuel_rate;
            let v1 = self.model.output(Signal::VehicleSpeed)?;
            s_integral += 0.5 * (v + v1) * h;
            v_prev = v;
            if has_fuel_mass {
                fig.fuel_mass_g = Some(self.model.output(Signal::FuelMass)? - fuel_mass_0);
            }
            self.log_fmu(rec, &ch, t1)?;
        }
        fig.collisions = safety.collisions.clone();
        self.model.terminate()?;
        Ok(())
    }

    fn on_lane_change_event(
        &mut self,
        ev: &LaneChangeEvent,
        t: f64,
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
                lanes.last_change_end_s = Some(t);
                (
                    "lane_change_abort_completed",
                    format!("back in lane {origin}"),
                )
            }
        };
        rec.write(
            ch.events,
            t,
            &EventMsg {
                time_s: t,
                kind,
                text,
                data: serde_json::to_value(ev).unwrap_or(serde_json::Value::Null),
            },
        )?;
        Ok(())
    }

    fn log_fmu(&self, rec: &mut Recorder, ch: &RunChannels, t: f64) -> Result<(), RunError> {
        let mut signals = BTreeMap::new();
        for s in &self.model.mapping().signals {
            if s.signal.direction() == crate::fmu::signal::Direction::Output {
                signals.insert(s.signal.name(), self.model.output(s.signal)?);
            }
        }
        rec.write(ch.ego_fmu, t, &FmuOutputsMsg { time_s: t, signals })?;
        Ok(())
    }

    fn log_traffic(&self, rec: &mut Recorder, ch: &RunChannels, t: f64) -> Result<(), RunError> {
        let kind_name = |k: VehicleKind| match k {
            VehicleKind::Car => "car",
            VehicleKind::Truck => "truck",
            VehicleKind::Ego => "ego",
        };
        let vehicles = self
            .world
            .vehicles()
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
    ) -> Result<(), RunError> {
        // The 3D scene: ego and nearby traffic as boxes (entities replaced every update).
        let p = &self.params;
        let stamp = FoxTime::from_s(t);
        let zero = FoxTime { sec: 0, nsec: 0 };
        let lat = self.planner.lane_change().lateral(t);
        let w = self.world.map().lane_width_m;
        let centre = |lane: usize| (lane as f64 + 0.5) * w;
        let ego_y = match (lat.origin, lat.target) {
            (Some(o), Some(tg)) => centre(o) + lat.fraction * (centre(tg) - centre(o)),
            _ => centre(usize::from(ego.lane)),
        };
        let mut cubes = vec![vehicle_cube(
            ego.s_m,
            p.ego_length_m,
            ego_y,
            p.ego_width_m,
            0.0,
            EGO_COLOR,
        )];
        let lanes_here = f64::from(self.world.road_at(ego.s_m).lanes);
        cubes.push(Cube {
            pose: Pose {
                position: Vec3 {
                    x: ego.s_m,
                    y: 0.5 * lanes_here * w,
                    z: -0.05,
                },
                orientation: Quat::yaw(0.0),
            },
            size: Vec3 {
                x: 2.0 * p.scene_range_m,
                y: lanes_here * w,
                z: 0.1,
            },
            color: ROAD_COLOR,
        });
        for v in self
            .world
            .vehicles()
            .filter(|v| (v.s_m - ego.s_m).abs() <= p.scene_range_m)
        {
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
                cubes,
            }],
        };
        rec.write(ch.scene, t, &scene)?;
        Ok(())
    }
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

/// Name of a planner's protocol for logs.
trait ProtocolName {
    fn protocol_name(&self) -> &'static str;
}

impl ProtocolName for Box<dyn Planner + Send> {
    fn protocol_name(&self) -> &'static str {
        match self.protocol() {
            multicruise_planner::Protocol::MultiCruise => "multicruise",
            multicruise_planner::Protocol::LaneFollowing => "lane-following",
        }
    }
}
