//! The longitudinal vehicle & powertrain model: a plain struct advanced by [`VehicleModel::step`].
//!
//! m_eff dv/dt = F_wheel − F_brake − (A + B v + C v²) − m g sin θ, integrated with a fixed internal
//! step of [`INTERNAL_STEP_S`]; the powertrain (engine, torque converter / lock-up, gear set) is
//! quasi-static within a step. See fmus/vdpt/README.md for the equations.

use crate::driveline::Driveline;
use crate::engine::RPM_TO_RAD_PER_S;
use crate::error::ModelError;
use crate::parameters::Parameters;
use crate::road_load::RoadLoad;
use crate::torque_converter::TorqueConverter;
use crate::vehicle_data::VehicleData;

/// Fixed internal integration step [s].
pub const INTERNAL_STEP_S: f64 = 1e-3;

/// Inputs, held constant over a call of [`VehicleModel::step`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Inputs {
    /// Demanded longitudinal acceleration [m/s²] (used unless `pedal_mode`).
    pub accel_demand_m_per_s2: f64,
    /// Road grade [rad], positive uphill.
    pub road_grade_rad: f64,
    /// Accelerator pedal [1], 0..1 (used in `pedal_mode`).
    pub accelerator_pedal: f64,
    /// Brake pedal [1], 0..1 (used in `pedal_mode`).
    pub brake_pedal: f64,
}

/// Outputs after the last step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Outputs {
    /// Vehicle speed [m/s].
    pub vehicle_speed_m_per_s: f64,
    /// Achieved acceleration [m/s²] (over the last internal step).
    pub vehicle_accel_m_per_s2: f64,
    /// Distance travelled since the start [m].
    pub distance_m: f64,
    /// Fuel rate [g/s].
    pub fuel_rate_g_per_s: f64,
    /// Fuel used since the start [g].
    pub fuel_mass_g: f64,
    /// Engine speed [rpm].
    pub engine_speed_rpm: f64,
    /// Engine brake torque at the crank [N·m] (negative when motored with fuel cut).
    pub engine_torque_n_m: f64,
    /// Selected gear (1..8).
    pub gear: u32,
    /// Friction brake force at the wheels [N].
    pub brake_force_n: f64,
    /// Lock-up clutch closed.
    pub lockup: bool,
    /// Deceleration fuel cut-off active.
    pub fuel_cut: bool,
}

#[derive(Debug, Clone, Copy)]
struct State {
    time_s: f64,
    v_m_per_s: f64,
    distance_m: f64,
    fuel_g: f64,
    gear: u32,
    locked: bool,
    since_shift_s: f64,
    last_shift_up: bool,
    load_filtered: f64,
    engine_rpm: f64,
    fuel_cut: bool,
    /// Time the current overrun has lasted before the fuel cut engaged [s].
    overrun_s: f64,
}

/// The operating point of one internal step.
#[derive(Debug, Clone, Copy)]
struct Point {
    engine_rpm: f64,
    crank_n_m: f64,
    wheel_force_n: f64,
    brake_n: f64,
    fuel_cut: bool,
    locked: bool,
    m_eff_kg: f64,
    /// Load demand for the shift schedule, 0..1.
    load: f64,
    /// Overrun detected, fuel cut still waiting for its entry delay.
    pending_overrun: bool,
}

/// The vehicle model.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    data: VehicleData,
    params: Parameters,
    road_load: RoadLoad,
    inputs: Inputs,
    state: State,
    out: Outputs,
}

impl VehicleModel {
    /// A model of the vehicle `data` with `params`, at rest or at `params.initial_speed_m_per_s`.
    pub fn new(data: VehicleData, params: Parameters) -> Result<Self, ModelError> {
        params.validate()?;
        let road_load = RoadLoad {
            a_n: params.roadload_a_n,
            b_n_s_per_m: params.roadload_b_n_s_per_m,
            c_n_s2_per_m2: params.roadload_c_n_s2_per_m2,
        };
        let v0 = params.initial_speed_m_per_s;
        let gear = data.driveline.schedule.initial_gear(v0, 0.2);
        let mut m = Self {
            state: State {
                time_s: 0.0,
                v_m_per_s: v0,
                distance_m: 0.0,
                fuel_g: 0.0,
                gear,
                locked: false,
                since_shift_s: data.driveline.min_shift_interval_s,
                last_shift_up: true,
                load_filtered: 0.2,
                engine_rpm: data.engine.idle_speed_rpm,
                fuel_cut: false,
                overrun_s: 0.0,
            },
            data,
            params,
            road_load,
            inputs: Inputs::default(),
            out: Outputs::default(),
        };
        let turbine = m.turbine_rpm(gear, v0);
        m.state.locked = m.data.driveline.lockup(false, gear, turbine);
        m.refresh_outputs();
        Ok(m)
    }

    /// The model with the vehicle folder's default parameters.
    pub fn with_defaults(data: VehicleData) -> Result<Self, ModelError> {
        let p = Parameters::defaults(&data);
        Self::new(data, p)
    }

    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    pub fn data(&self) -> &VehicleData {
        &self.data
    }

    /// Sets the inputs used by the next steps (non-finite values are the caller's to reject).
    pub fn set_inputs(&mut self, inputs: Inputs) {
        self.inputs = inputs;
    }

    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// Simulated time since the start [s].
    pub fn time_s(&self) -> f64 {
        self.state.time_s
    }

    /// Advances the model by `dt_s` [s] (any positive length: whole internal steps plus a remainder).
    pub fn step(&mut self, dt_s: f64) -> Result<(), ModelError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ModelError::StepSize(dt_s));
        }
        let ratio = dt_s / INTERNAL_STEP_S;
        let rounded = ratio.round();
        let (n, rest) = if (ratio - rounded).abs() < 1e-9 * ratio.max(1.0) {
            (rounded as u64, 0.0)
        } else {
            let n = ratio.floor();
            (n as u64, dt_s - n * INTERNAL_STEP_S)
        };
        // The inputs are held over the call: the grade force is the same for every internal step.
        let f_grade = self.grade_force_n();
        for _ in 0..n {
            self.step_internal(INTERNAL_STEP_S, f_grade);
        }
        if rest > 1e-12 {
            self.step_internal(rest, f_grade);
        }
        self.state.time_s += dt_s;
        Ok(())
    }

    #[inline]
    fn turbine_rpm(&self, gear: u32, v_m_per_s: f64) -> f64 {
        let i = self.data.driveline.ratio(gear) * self.params.final_drive;
        v_m_per_s / self.params.wheel_radius_m * i / RPM_TO_RAD_PER_S
    }

    /// Grade resistance m g sin θ [N] at the current grade input.
    #[inline]
    fn grade_force_n(&self) -> f64 {
        self.params.mass_kg
            * self.data.spec.body.gravity_m_per_s2
            * self.inputs.road_grade_rad.sin()
    }

    /// The powertrain operating point for the current state and inputs; `f_grade` is
    /// [`Self::grade_force_n`] (computed once per [`Self::step`]).
    fn evaluate(&self, f_grade: f64) -> Point {
        let d = &self.data;
        let eng = &d.engine;
        let dl = &d.driveline;
        let p = &self.params;
        let s = &self.state;
        let v = s.v_m_per_s;
        let r = p.wheel_radius_m;
        let g = s.gear;
        let i = dl.ratio(g) * p.final_drive;
        let eta = dl.efficiency(g);
        let nt = self.turbine_rpm(g, v);
        let locked = dl.lockup(s.locked, g, nt);
        let j_up = if locked {
            eng.inertia_kg_m2 + dl.input_inertia_kg_m2
        } else {
            dl.input_inertia_kg_m2
        };
        let m_eff = p.mass_kg + (d.spec.body.wheel_inertia_kg_m2 + j_up * i * i) / (r * r);
        let f_rl = self.road_load.force_n(v);
        let fuel_cut_allowed =
            locked && v >= eng.fuel_cut_resume_speed_m_per_s && nt >= eng.fuel_cut_min_engine_rpm;

        // Driver demand → turbine torque request (N·m), plus the brake request in pedal mode.
        let (turbine_req, f_req, pedal_brake) = if p.pedal_mode {
            let pedal = self.inputs.accelerator_pedal.clamp(0.0, 1.0);
            let n_e = if locked { nt } else { s.engine_rpm };
            let losses = eng.accessory_torque_n_m(n_e) + dl.pump_drag_torque_n_m;
            let t_closed = if fuel_cut_allowed {
                eng.motoring_torque_n_m(n_e)
            } else {
                0.0
            };
            let crank = t_closed + pedal * (eng.full_load_torque_n_m(n_e) - t_closed);
            let req = if pedal <= 0.0 {
                f64::NEG_INFINITY
            } else if locked {
                crank - losses
            } else {
                let nu = (nt / n_e.max(1.0)).min(1.0);
                d.torque_converter.torque_ratio(nu) * (crank - losses)
            };
            let brake = self.inputs.brake_pedal.clamp(0.0, 1.0) * d.spec.brakes.max_brake_force_n;
            (req, None, brake)
        } else {
            let f_req = m_eff * self.inputs.accel_demand_m_per_s2 + f_rl + f_grade;
            (
                Driveline::turbine_torque(f_req * r, i, eta),
                Some(f_req),
                0.0,
            )
        };

        let mut pending_overrun = false;
        // The full-load torque at the engine speed found, where a branch already looked it up.
        let mut full_load_n_m = None;
        let (engine_rpm, crank, turbine, fuel_cut, crank_req) = if locked {
            let n_e = nt;
            let losses = eng.accessory_torque_n_m(n_e) + dl.pump_drag_torque_n_m;
            let crank_req = turbine_req + losses;
            // Overrun: once the demand asks for no more crank torque than the motoring engine
            // gives, fuel is cut (the engine then motors, the brakes add what is missing);
            // fuelling resumes when the request rises above the exit threshold (hysteresis).
            // Thresholds are relative to the motoring torque, so that a gentle deceleration
            // demand (less than engine braking) is met with a lightly fuelled engine instead
            // of being overshot — an acceleration-tracking controller, not a driver lifting off
            // (a released accelerator pedal asks for −∞ and always cuts).
            let motoring = eng.motoring_torque_n_m(n_e);
            let threshold = motoring
                + if s.fuel_cut {
                    eng.fuel_cut_exit_torque_n_m
                } else {
                    eng.fuel_cut_enter_torque_n_m
                };
            let overrun = fuel_cut_allowed && crank_req <= threshold;
            // Entry delay (drivability): fuel is cut only after the overrun has lasted
            // fuel_cut_delay_s; meanwhile the engine runs closed-throttle with fuel.
            let cut = overrun && (s.fuel_cut || s.overrun_s >= eng.fuel_cut_delay_s);
            pending_overrun = overrun && !cut;
            let crank = if cut {
                motoring
            } else {
                let full_load = eng.full_load_torque_n_m(n_e);
                full_load_n_m = Some(full_load);
                crank_req.clamp(motoring.min(0.0), full_load)
            };
            (n_e, crank, crank - losses, cut, crank_req)
        } else {
            let tc = &d.torque_converter;
            let idle = eng.idle_speed_rpm;
            let creep = tc.turbine_torque_n_m(idle, nt);
            if turbine_req > creep && turbine_req > 0.0 {
                let lo = idle.max(nt);
                let hi = eng.max_speed_rpm;
                let losses = |n: f64| eng.accessory_torque_n_m(n) + dl.pump_drag_torque_n_m;
                let mut n_e = TorqueConverter::solve_pump_speed(lo, hi, |n| {
                    tc.turbine_torque_n_m(n, nt) - turbine_req
                });
                let full_load = eng.full_load_torque_n_m(n_e);
                if tc.pump_torque_n_m(n_e, nt) + losses(n_e) > full_load {
                    // The engine cannot absorb that pump torque: it settles where they balance.
                    n_e = TorqueConverter::solve_pump_speed(lo, hi, |n| {
                        tc.pump_torque_n_m(n, nt) + losses(n) - eng.full_load_torque_n_m(n)
                    });
                } else {
                    full_load_n_m = Some(full_load);
                }
                let crank = tc.pump_torque_n_m(n_e, nt) + losses(n_e);
                let nu = (nt / n_e).min(1.0);
                let crank_req = turbine_req / tc.torque_ratio(nu) + losses(n_e);
                (n_e, crank, tc.turbine_torque_n_m(n_e, nt), false, crank_req)
            } else {
                // Idle-speed governor holds the idle speed against the converter's drag; held at
                // standstill by the brakes, the clutch-slip idle control reduces that drag.
                let held = v <= 0.0
                    && match f_req {
                        Some(f) => f < creep * i * eta / r,
                        None => self.inputs.brake_pedal > 0.0,
                    };
                let slip = if held {
                    dl.standstill_drag_fraction
                } else {
                    1.0
                };
                let losses = eng.accessory_torque_n_m(idle) + dl.pump_drag_torque_n_m;
                let crank = slip * tc.pump_torque_n_m(idle, nt) + losses;
                (idle, crank, slip * creep, false, 0.0)
            }
        };
        let wheel_force = Driveline::wheel_torque(turbine, i, eta) / r;
        let brake = match f_req {
            // Below 1 mN the difference is rounding, not braking.
            Some(f_req) if wheel_force - f_req > 1e-3 => {
                (wheel_force - f_req).min(d.spec.brakes.max_brake_force_n)
            }
            Some(_) => 0.0,
            None => pedal_brake,
        };
        let load = if p.pedal_mode {
            self.inputs.accelerator_pedal.clamp(0.0, 1.0)
        } else if brake > 0.0 {
            0.0
        } else {
            let full_load = full_load_n_m.unwrap_or_else(|| eng.full_load_torque_n_m(engine_rpm));
            (crank_req / full_load.max(1.0)).clamp(0.0, 1.0)
        };
        Point {
            engine_rpm,
            crank_n_m: crank,
            wheel_force_n: wheel_force,
            brake_n: brake,
            fuel_cut,
            locked,
            m_eff_kg: m_eff,
            load,
            pending_overrun,
        }
    }

    /// One internal step of `dt` [s]; `f_grade` is [`Self::grade_force_n`].
    fn step_internal(&mut self, dt: f64, f_grade: f64) {
        let pt = self.evaluate(f_grade);
        let d = &self.data;
        let eng = &d.engine;
        let p = &self.params;
        let v = self.state.v_m_per_s;
        let f_drive = pt.wheel_force_n - f_grade;
        let (v_new, accel) = if v <= 0.0 && f_drive <= pt.brake_n + p.roadload_a_n {
            // Held at standstill by brakes and rolling resistance (no roll-back).
            (0.0, 0.0)
        } else {
            let resist = if v <= 0.0 {
                p.roadload_a_n
            } else {
                self.road_load.force_n(v)
            };
            let a = (f_drive - pt.brake_n - resist) / pt.m_eff_kg;
            let v1 = v + a * dt;
            if v1 < 0.0 { (0.0, -v / dt) } else { (v1, a) }
        };

        // Fuel: map at the crank torque; in open-converter operation the engine also supplies the
        // power to change its own speed (its inertia is in m_eff only when locked).
        let fuel_rate = if pt.fuel_cut {
            0.0
        } else {
            let inertia_n_m = if !pt.locked && !self.state.locked {
                eng.inertia_kg_m2 * (pt.engine_rpm - self.state.engine_rpm) * RPM_TO_RAD_PER_S / dt
            } else {
                0.0
            };
            eng.fuel_rate_g_per_s(pt.engine_rpm, pt.crank_n_m + inertia_n_m)
        };

        let st = &mut self.state;
        st.distance_m += 0.5 * (v + v_new) * dt;
        st.v_m_per_s = v_new;
        st.fuel_g += fuel_rate * dt;
        st.engine_rpm = pt.engine_rpm;
        st.locked = pt.locked;
        st.fuel_cut = pt.fuel_cut;
        st.overrun_s = if pt.pending_overrun {
            st.overrun_s + dt
        } else {
            0.0
        };

        // Shift logic on the filtered load.
        let dl = &d.driveline;
        let tau = dl.shift_load_filter_s.max(dt);
        st.load_filtered += (pt.load - st.load_filtered) * (dt / tau);
        st.since_shift_s += dt;
        let mut g = dl.schedule.select(st.gear, v_new, st.load_filtered);
        let i_of = |g: u32| dl.ratio(g) * p.final_drive / p.wheel_radius_m / RPM_TO_RAD_PER_S;
        // Never downshift into over-speed; upshift at the rev limit.
        while g < st.gear && v_new * i_of(g) > eng.max_speed_rpm * 0.97 {
            g += 1;
        }
        if g == st.gear && g < dl.gears() && v_new * i_of(g) > eng.max_speed_rpm {
            g += 1;
        }
        if g != st.gear {
            // Anti-hunting: a reversal of direction waits min_shift_interval_s, a further shift
            // in the same direction (coast-down or kick-down sequences) min_shift_interval_same_s.
            let up = g > st.gear;
            let wait = if up == st.last_shift_up {
                dl.min_shift_interval_same_s
            } else {
                dl.min_shift_interval_s
            };
            if st.since_shift_s >= wait {
                st.gear = g;
                st.since_shift_s = 0.0;
                st.last_shift_up = up;
                st.locked = st.locked && g >= dl.lockup_min_gear;
            }
        }

        self.out = Outputs {
            vehicle_speed_m_per_s: v_new,
            vehicle_accel_m_per_s2: accel,
            distance_m: st.distance_m,
            fuel_rate_g_per_s: fuel_rate,
            fuel_mass_g: st.fuel_g,
            engine_speed_rpm: pt.engine_rpm,
            engine_torque_n_m: pt.crank_n_m,
            gear: st.gear,
            brake_force_n: pt.brake_n,
            lockup: pt.locked,
            fuel_cut: pt.fuel_cut,
        };
    }

    /// Outputs at the current state without advancing time (used at initialisation).
    fn refresh_outputs(&mut self) {
        let pt = self.evaluate(self.grade_force_n());
        let fuel_rate = if pt.fuel_cut {
            0.0
        } else {
            self.data
                .engine
                .fuel_rate_g_per_s(pt.engine_rpm, pt.crank_n_m)
        };
        self.state.engine_rpm = pt.engine_rpm;
        self.out = Outputs {
            vehicle_speed_m_per_s: self.state.v_m_per_s,
            vehicle_accel_m_per_s2: 0.0,
            distance_m: self.state.distance_m,
            fuel_rate_g_per_s: fuel_rate,
            fuel_mass_g: self.state.fuel_g,
            engine_speed_rpm: pt.engine_rpm,
            engine_torque_n_m: pt.crank_n_m,
            gear: self.state.gear,
            brake_force_n: pt.brake_n,
            lockup: pt.locked,
            fuel_cut: pt.fuel_cut,
        };
    }

    /// Re-evaluates the outputs for new inputs without advancing time.
    pub fn update_outputs(&mut self) {
        self.refresh_outputs();
    }
}
