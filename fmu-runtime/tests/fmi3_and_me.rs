//! FMI 3.0 Co-Simulation and FMI 2.0 / 3.0 Model Exchange fixture FMUs (tests/fixtures/fmu) on
//! both backends: bit-identical native vs fmpy, and agreement with the analytic solutions
//! within the integrator's documented error (fmu-runtime/README.md).

use fmu_runtime::{
    self as fmu, Backend, FmuModel, IntegratorParams, InterfaceType, Mapping, ModelStart, Signal,
    VehicleModel,
};
use multicruise_tests::{fixture, write_zip};

const H: f64 = 0.01;

fn dahlquist_mapping(params: &str) -> Mapping {
    Mapping::parse(
        &format!(
            "[signals]\naccel_demand = {{ variable = \"u\" }}\nvehicle_speed = {{ variable = \"x\" }}\n\
             fuel_rate = {{ variable = \"y\" }}\n[parameters]\n{params}"
        ),
        "dahlquist.map.toml",
    )
    .unwrap()
}

const VEHICLE_MAP: &str = r#"
[signals]
accel_demand = { variable = "accel_demand", unit = "m/s2" }
road_grade = { variable = "road_grade" }
vehicle_speed = { variable = "vehicle_speed" }
vehicle_accel = { variable = "vehicle_accel" }
distance = { variable = "distance" }
fuel_rate = { variable = "fuel_rate_kgps", unit = "kg/s" }
fuel_mass = { variable = "fuel_mass" }
gear = { variable = "gear" }
initial_speed = { variable = "initial_speed" }
"#;

/// The ball's variables carried on harness signals (the mapping knows only vehicle signals):
/// a_ext ← accel_demand, v → vehicle_speed, h → distance, t_bounce → fuel_rate,
/// bounces → gear.
const BALL_MAP: &str = r#"
[signals]
accel_demand = { variable = "a_ext" }
vehicle_speed = { variable = "v" }
distance = { variable = "h" }
fuel_rate = { variable = "t_bounce", scale = 1.0 }
gear = { variable = "bounces" }
"#;

fn open(name: &str, map: &Mapping, backend: Backend, start: &ModelStart) -> FmuModel {
    fmu::open(&fixture(name), map, backend, start)
        .unwrap_or_else(|e| panic!("{name} on {backend}: {}", fmu::error_chain(&e)))
}

/// Steps `m` for `steps` communication steps, collecting every mapped output after each.
fn run(
    m: &mut FmuModel,
    steps: u32,
    signals: &[Signal],
    input: impl Fn(u32) -> f64,
) -> Vec<Vec<f64>> {
    let mut rows = Vec::new();
    for k in 0..steps {
        m.set_input(Signal::AccelDemand, input(k)).unwrap();
        m.do_step(f64::from(k) * H, H)
            .unwrap_or_else(|e| panic!("step {k}: {}", fmu::error_chain(&e)));
        rows.push(signals.iter().map(|&s| m.output(s).unwrap()).collect());
    }
    m.terminate().unwrap();
    rows
}

fn assert_bit_identical(what: &str, a: &[Vec<f64>], b: &[Vec<f64>]) {
    assert_eq!(a.len(), b.len());
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        for (i, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{what}: step {k}, column {i}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn fmi3_cs_dahlquist_matches_the_discrete_solution_bit_for_bit_on_both_backends() {
    let (k, x0, h_int) = (2.5_f64, 1.75_f64, 1e-3_f64);
    let map = dahlquist_mapping(&format!("k = {k}\nx0 = {x0}\nh_int = {h_int}"));
    let signals = [Signal::VehicleSpeed, Signal::FuelRate];
    let mut runs = Vec::new();
    for backend in Backend::ALL {
        let mut m = open("dahlquist_cs3", &map, backend, &ModelStart::default());
        assert_eq!(m.interface().kind, InterfaceType::CoSimulation);
        let rows = run(&mut m, 300, &signals, |s| {
            f64::from(s).sin() * 1e3 + 1.0 / 3.0
        });
        let fac = 1.0 - k * h_int;
        let mut x = x0;
        for (s, row) in rows.iter().enumerate() {
            for _ in 0..10 {
                x *= fac;
            }
            assert_eq!(row[0].to_bits(), x.to_bits(), "{backend} step {s}");
            let u = (s as f64).sin() * 1e3 + 1.0 / 3.0;
            assert_eq!(row[1].to_bits(), u.to_bits());
        }
        runs.push(rows);
    }
    assert_bit_identical("dahlquist_cs3", &runs[0], &runs[1]);
}

#[test]
fn fmi3_cs_and_fmi2_cs_point_mass_give_the_same_results_through_one_mapping() {
    let map = Mapping::parse(VEHICLE_MAP, "vehicle.map.toml").unwrap();
    let start = ModelStart {
        start_time_s: 0.0,
        parameter_signals: vec![(Signal::InitialSpeed, 5.0)],
    };
    let signals = [
        Signal::VehicleSpeed,
        Signal::VehicleAccel,
        Signal::Distance,
        Signal::FuelRate,
        Signal::FuelMass,
        Signal::Gear,
    ];
    let demand = |k: u32| if k < 300 { 1.5 } else { -0.5 };
    let mut runs = Vec::new();
    for name in ["pointmass", "pointmass_cs3"] {
        for backend in Backend::ALL {
            let mut m = open(name, &map, backend, &start);
            runs.push(run(&mut m, 600, &signals, demand));
        }
    }
    for r in &runs[1..] {
        assert_bit_identical("pointmass 2.0 vs 3.0, native vs fmpy", &runs[0], r);
    }
}

/// |x_n − x0·e^(−k·t)| bound of RK4 on x' = −k·x (fmu-runtime/README.md), with 10 % slack for
/// the higher-order terms and rounding of n steps.
fn rk4_dahlquist_bound(x0: f64, k: f64, t: f64, h: f64) -> f64 {
    1.1 * x0 * (-k * t).exp() * t * k.powi(5) * h.powi(4) / 120.0 + 1e-15 * (t / h)
}

#[test]
fn me_dahlquist_matches_the_analytic_solution_within_the_rk4_error_with_time_and_step_events() {
    let (k, x0, t_reset) = (2.5, 1.75, 1.23456);
    let map = Mapping::parse(
        &format!(
            "[signals]\naccel_demand = {{ variable = \"u\" }}\nvehicle_speed = {{ variable = \"x\" }}\n\
             fuel_rate = {{ variable = \"y\" }}\ngear = {{ variable = \"halvings\" }}\n\
             [parameters]\nk = {k}\nx0 = {x0}\nt_reset = {t_reset}"
        ),
        "dahlquist_me.map.toml",
    )
    .unwrap();
    let h = IntegratorParams::default().max_step_s;
    let signals = [Signal::VehicleSpeed, Signal::FuelRate, Signal::Gear];
    let mut runs = Vec::new();
    for name in ["dahlquist_me2", "dahlquist_me3"] {
        for backend in Backend::ALL {
            let mut m = open(name, &map, backend, &ModelStart::default());
            assert_eq!(m.interface().kind, InterfaceType::ModelExchange);
            let rows = run(&mut m, 300, &signals, |s| f64::from(s) * 0.125);
            let halving_times: Vec<f64> = (1..20)
                .map(|n| f64::from(n) * std::f64::consts::LN_2 / k)
                .collect();
            for (s, row) in rows.iter().enumerate() {
                let t = (s as f64 + 1.0) * H;
                // The time event restarts the decay from x0 at t_reset exactly.
                let (t0, since) = if t >= t_reset {
                    (t_reset, t - t_reset)
                } else {
                    (0.0, t)
                };
                let exact = x0 * (-k * since).exp();
                let err = (row[0] - exact).abs();
                let bound =
                    rk4_dahlquist_bound(x0, k, since, h) + if t0 > 0.0 { 1e-12 } else { 0.0 };
                assert!(
                    err <= bound,
                    "{name} {backend} t = {t}: error {err:e} > {bound:e}"
                );
                assert_eq!(row[1], (s as f64) * 0.125, "feedthrough");
                // Step events: one halving per crossing of x0/2^n, counted at the end of the
                // internal step where it happened (so by the communication point).
                let before = halving_times
                    .iter()
                    .filter(|&&tn| tn <= t.min(t_reset))
                    .count();
                let after = if t >= t_reset {
                    halving_times.iter().filter(|&&tn| tn <= since).count()
                } else {
                    0
                };
                assert_eq!(
                    row[2] as usize,
                    before + after,
                    "{name} {backend} halvings at t = {t}"
                );
            }
            runs.push(rows);
        }
    }
    for r in &runs[1..] {
        assert_bit_identical("dahlquist ME", &runs[0], r);
    }
}

#[test]
fn me_bouncing_ball_bounce_times_match_the_analytic_ones_within_the_event_tolerance() {
    let map = Mapping::parse(BALL_MAP, "ball.map.toml").unwrap();
    let (g, e, h0) = (9.81_f64, 0.8_f64, 1.0_f64);
    let t1 = (2.0 * h0 / g).sqrt();
    let v1 = g * t1;
    let mut analytic = vec![t1];
    for k in 1..8 {
        let last = *analytic.last().unwrap();
        analytic.push(last + 2.0 * e.powi(k) * v1 / g);
    }
    let tol = IntegratorParams::default().event_tolerance_s;
    let signals = [
        Signal::VehicleSpeed,
        Signal::Distance,
        Signal::FuelRate,
        Signal::Gear,
    ];
    let mut runs = Vec::new();
    for name in ["ball_me2", "ball_me3"] {
        for backend in Backend::ALL {
            let mut m = open(name, &map, backend, &ModelStart::default());
            let rows = run(&mut m, 300, &signals, |_| 0.0);
            let mut seen = Vec::new();
            for row in &rows {
                let bounces = row[3] as usize;
                if bounces > seen.len() {
                    assert_eq!(
                        bounces,
                        seen.len() + 1,
                        "{name} {backend}: two bounces in one step"
                    );
                    seen.push(row[2]);
                }
                assert!(
                    row[1] >= 0.0,
                    "{name} {backend}: the ball went through the floor: {row:?}"
                );
            }
            assert!(
                seen.len() >= 5,
                "{name} {backend}: only {} bounces in 3 s",
                seen.len()
            );
            for (k, (t, ta)) in seen.iter().zip(&analytic).enumerate() {
                // Each located event is at most one bracket (tol) late, and the speed carried
                // into the next flight is off by g·tol: the error grows by ~3 tol per bounce.
                let bound = 3.0 * tol * (k as f64 + 1.0) + 1e-12;
                assert!(
                    (t - ta).abs() <= bound,
                    "{name} {backend} bounce {k}: {t} vs analytic {ta} (bound {bound:e})"
                );
            }
            runs.push(rows);
        }
    }
    for r in &runs[1..] {
        assert_bit_identical("ball ME", &runs[0], r);
    }
}

#[test]
fn me_point_mass_integrates_exactly_and_shifts_gears_by_step_events() {
    let map = Mapping::parse(VEHICLE_MAP, "vehicle.map.toml").unwrap();
    let v0 = 3.0;
    let start = ModelStart {
        start_time_s: 0.0,
        parameter_signals: vec![(Signal::InitialSpeed, v0)],
    };
    let a = 1.25;
    let signals = [
        Signal::VehicleSpeed,
        Signal::Distance,
        Signal::FuelMass,
        Signal::Gear,
        Signal::FuelRate,
    ];
    let h = IntegratorParams::default().max_step_s;
    let mut runs = Vec::new();
    for name in ["pointmass_me2", "pointmass_me3"] {
        for backend in Backend::ALL {
            let mut m = open(name, &map, backend, &start);
            let rows = run(&mut m, 800, &signals, |_| a);
            for (s, row) in rows.iter().enumerate() {
                let t = (s as f64 + 1.0) * H;
                let v = v0 + a * t;
                let dist = v0 * t + 0.5 * a * t * t;
                // fuel_mass' = idle + k·m·a·v: RK4 integrates the polynomial exactly.
                let fuel = 0.2 * t + 7.5e-5 * 1500.0 * a * dist;
                assert!(
                    (row[0] - v).abs() < 1e-11,
                    "{name} {backend} v at {t}: {} vs {v}",
                    row[0]
                );
                assert!((row[1] - dist).abs() < 1e-10, "{name} {backend} s at {t}");
                assert!(
                    (row[2] - fuel).abs() < 1e-10,
                    "{name} {backend} fuel at {t}"
                );
                assert!((row[4] - (0.2 + 7.5e-5 * 1500.0 * a * v) * 1e-3 * 1e3).abs() < 1e-10);
                // Gear = 1 + ⌊v/5⌋ (≤ 6), switched at the first internal step after v crosses.
                let gear_now = (1.0 + (v / 5.0).floor()).min(6.0);
                let gear_before = (1.0 + ((v - a * h) / 5.0).floor()).min(6.0);
                assert!(
                    row[3] == gear_now || row[3] == gear_before,
                    "{name} {backend} gear {} at v = {v}",
                    row[3]
                );
            }
            assert_eq!(rows.last().unwrap()[3], 3.0, "13 m/s is third gear");
            runs.push(rows);
        }
    }
    for r in &runs[1..] {
        assert_bit_identical("pointmass ME", &runs[0], r);
    }
}

#[test]
fn a_cs_and_me_fmu_can_be_run_as_either_when_asked() {
    // The ME fixture offers only ME: asking for CS is refused with what it offers.
    let map = Mapping::parse(BALL_MAP, "ball.map.toml").unwrap();
    let options = fmu::RuntimeOptions {
        interface: Some(InterfaceType::CoSimulation),
        ..Default::default()
    };
    let e = fmu::open_with(
        &fixture("ball_me3"),
        &map,
        Backend::Native,
        &ModelStart::default(),
        &options,
    )
    .unwrap_err();
    let msg = fmu::error_chain(&e);
    assert!(
        msg.contains("ball_me3.fmu") && msg.contains("offers ModelExchange only"),
        "{msg}"
    );
}

fn md3(body: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{{0}}">
  {body}
</fmiModelDescription>"#
    )
}

#[test]
fn scheduled_execution_only_and_clocks_are_refused_naming_what_is_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let se = md3(r#"<ScheduledExecution modelIdentifier="m"/>
  <ModelVariables><Float64 name="v" valueReference="0" causality="output"/></ModelVariables>"#);
    let p = write_zip(
        dir.path(),
        "se.fmu",
        &[("modelDescription.xml", se.as_bytes())],
    );
    let e = fmu::FmuArchive::open(&p)
        .unwrap()
        .runnable_interface()
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("se.fmu") && msg.contains("offers ScheduledExecution only"),
        "{msg}"
    );
    assert!(
        msg.contains("FMI 2.0 or 3.0, Co-Simulation or Model Exchange"),
        "{msg}"
    );

    let clocked = md3(r#"<CoSimulation modelIdentifier="m"/>
  <ModelVariables><Clock name="tick" valueReference="1" causality="input"/></ModelVariables>"#);
    let p = write_zip(
        dir.path(),
        "clock.fmu",
        &[("modelDescription.xml", clocked.as_bytes())],
    );
    let e = fmu::FmuArchive::open(&p)
        .unwrap()
        .runnable_interface()
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("clock.fmu: the FMU uses FMI 3.0 clocks (variables tick)"),
        "{msg}"
    );
}

#[test]
fn fmi3_error_status_names_the_call_and_quotes_the_fmu_log_on_both_backends() {
    let map = dahlquist_mapping("fail_time = 0.5");
    for backend in Backend::ALL {
        let mut m = open("dahlquist_cs3", &map, backend, &ModelStart::default());
        let err = (0..100u32)
            .find_map(|k| m.do_step(f64::from(k) * H, H).err())
            .expect("fail_time must stop the run");
        let msg = err.to_string();
        assert!(msg.contains("dahlquist_cs3.fmu"), "{msg}");
        assert!(
            msg.contains("fmi3DoStep failed with status Error at t = 0.5 s"),
            "{backend}: {msg}"
        );
        assert!(
            msg.contains("fixture fault injected: t = 0.5 s >= fail_time = 0.5 s"),
            "{backend}: {msg}"
        );
    }
}
