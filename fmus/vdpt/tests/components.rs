//! Unit-level checks of the model's pieces on the bundled sedan data.

mod common;
use common::*;
use vdpt::engine_map_construction::{EngineFacts, fuel_map_csv, motoring_csv};
use vdpt::torque_converter::TorqueConverter;
use vdpt::{INTERNAL_STEP_S, Inputs, Parameters, VehicleModel};

#[test]
fn shipped_engine_tables_match_their_construction() {
    // The CSVs in the vehicle folder must be what build_engine_map writes from vehicle.toml.
    let d = data();
    let c = d
        .spec
        .engine_map_construction
        .as_ref()
        .expect("construction");
    let facts = EngineFacts {
        displacement_l: d.spec.engine.displacement_l,
        max_speed_rpm: d.spec.engine.max_speed_rpm,
        fuel_lhv_j_per_g: d.spec.engine.fuel_lhv_j_per_g,
        full_load: &d.engine.full_load,
    };
    let dir = vdpt::bundled_vehicle_dir();
    let shipped = std::fs::read_to_string(dir.join(&d.spec.tables.fuel_map)).unwrap();
    assert!(
        shipped == fuel_map_csv(c, &facts),
        "engine_fuel_map.csv is stale: run build_engine_map"
    );
    let shipped = std::fs::read_to_string(dir.join(&d.spec.tables.motoring)).unwrap();
    assert!(
        shipped == motoring_csv(c, &facts),
        "engine_motoring.csv is stale: run build_engine_map"
    );
}

#[test]
fn fuel_map_interpolates_monotonically_and_reaches_zero_at_motoring() {
    let e = data().engine;
    for n in [700.0, 1250.0, 2100.0, 3333.0, 5000.0] {
        let mut last = -1.0;
        for k in 0..=40 {
            let t = k as f64 * 6.0;
            let f = e.fuel_rate_g_per_s(n, t);
            assert!(f > last, "fuel must rise with torque at {n} rpm, {t} N.m");
            last = f;
        }
        // Between grid nodes the value lies between the neighbours (bilinear).
        let (a, b) = (e.fuel_rate_g_per_s(n, 100.0), e.fuel_rate_g_per_s(n, 120.0));
        let mid = e.fuel_rate_g_per_s(n, 110.0);
        assert!(mid > a && mid < b);
        // The Willans line runs on below zero torque and ends at the motoring torque.
        assert!(
            e.fuel_rate_g_per_s(n, e.motoring_torque_n_m(n)) < 0.5 * e.fuel_rate_g_per_s(n, 0.0)
        );
        assert_eq!(e.fuel_rate_g_per_s(n, -60.0), 0.0);
    }
    // Brake-specific fuel at a mid-map point is that of a ~40 % efficient engine: 200-240 g/kWh.
    let p_kw = 150.0 * 2500.0 * std::f64::consts::PI / 30.0 / 1000.0;
    let bsfc = e.fuel_rate_g_per_s(2500.0, 150.0) * 3600.0 / p_kw;
    assert!((200.0..240.0).contains(&bsfc), "BSFC {bsfc} g/kWh");
}

#[test]
fn full_load_curve_has_the_published_peaks() {
    let e = data().engine;
    assert!((e.full_load_torque_n_m(5000.0) - 250.0).abs() < 1.0);
    let p_kw = e.full_load_torque_n_m(6600.0) * 6600.0 * std::f64::consts::PI / 30.0 / 1000.0;
    assert!((p_kw - 151.0).abs() < 1.0, "{p_kw} kW");
    assert_eq!(e.full_load_torque_n_m(7000.0), 0.0, "rev limiter");
}

#[test]
fn shift_schedule_is_monotonic_with_hysteresis() {
    let s = data().driveline.schedule;
    for l in [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0] {
        for g in 1..8 {
            assert!(s.upshift_speed_m_per_s(g + 1, l) > s.upshift_speed_m_per_s(g, l) || g == 7);
            assert!(s.downshift_speed_m_per_s(g + 1, l) < s.upshift_speed_m_per_s(g, l));
            if g > 1 {
                assert!(s.downshift_speed_m_per_s(g + 1, l) > s.downshift_speed_m_per_s(g, l));
            }
        }
        for g in 1..8 {
            assert!(
                s.upshift_speed_m_per_s(g, (l + 0.1_f64).min(1.0)) >= s.upshift_speed_m_per_s(g, l)
            );
        }
    }
    // Light-load cruise at 100 km/h in top gear, kick-down at full load.
    assert_eq!(s.select(8, 100.0 / 3.6, 0.3), 8);
    assert!(s.select(8, 100.0 / 3.6, 1.0) <= 5);
    assert_eq!(s.initial_gear(0.0, 0.2), 1);
}

#[test]
fn torque_converter_multiplies_at_stall_and_couples_near_one() {
    let tc = data().torque_converter;
    let stall = tc.turbine_torque_n_m(2000.0, 0.0) / tc.pump_torque_n_m(2000.0, 0.0);
    assert!((stall - 2.0).abs() < 1e-9);
    assert_eq!(tc.pump_torque_n_m(2000.0, 2000.0), 0.0);
    assert_eq!(
        tc.pump_torque_n_m(2000.0, 2500.0),
        0.0,
        "overrun carries no torque"
    );
    // Turbine torque rises with pump speed at a fixed turbine speed, and the solver inverts it.
    let mut last = 0.0;
    for n in (1100..4000).step_by(100) {
        let t = tc.turbine_torque_n_m(n as f64, 1000.0);
        assert!(t > last);
        last = t;
    }
    let n = TorqueConverter::solve_pump_speed(1000.0, 6800.0, |n| {
        tc.turbine_torque_n_m(n, 1000.0) - 150.0
    });
    assert!((tc.turbine_torque_n_m(n, 1000.0) - 150.0).abs() < 1e-6);
}

#[test]
fn road_load_and_coast_down_match_the_coefficients() {
    // Coasting in neutral is not modelled; at 100 km/h with zero demand the controller must hold
    // F = A + B v + C v² exactly (the achieved acceleration is ~0).
    let mut m = model_at(100.0 / 3.6);
    m.set_inputs(accel(0.0));
    m.step(5.0).unwrap();
    let o = m.outputs();
    assert!(
        o.vehicle_accel_m_per_s2.abs() < 1e-6,
        "{}",
        o.vehicle_accel_m_per_s2
    );
    assert!((o.vehicle_speed_m_per_s - 100.0 / 3.6).abs() < 1e-4);
    assert_eq!(o.gear, 8);
    assert!(o.lockup);
    // Cruise fuel of a ~12 kW road load: 0.7-1.0 g/s (4-5.5 L/100 km).
    assert!(
        (0.7..1.0).contains(&o.fuel_rate_g_per_s),
        "{}",
        o.fuel_rate_g_per_s
    );
}

#[test]
fn warm_idle_fuel_is_inside_the_measured_band() {
    let mut m = model_at(0.0);
    m.set_inputs(accel(0.0));
    m.step(5.0).unwrap();
    let f0 = m.outputs().fuel_mass_g;
    m.step(60.0).unwrap();
    let idle = (m.outputs().fuel_mass_g - f0) / 60.0;
    assert!(
        (0.130..=0.143).contains(&idle),
        "idle fuel {idle} g/s (dyno: 0.130-0.143)"
    );
    assert_eq!(m.outputs().vehicle_speed_m_per_s, 0.0, "held by the brakes");
    assert!(m.outputs().brake_force_n > 0.0);
    assert!((m.outputs().engine_speed_rpm - 650.0).abs() < 1e-9);
}

#[test]
fn fuel_is_cut_on_deceleration_and_resumes_near_a_stop() {
    let mut m = model_at(60.0 / 3.6);
    m.set_inputs(accel(-1.0));
    m.step(1.0).unwrap();
    assert!(m.outputs().fuel_cut);
    assert_eq!(m.outputs().fuel_rate_g_per_s, 0.0);
    assert!(m.outputs().engine_torque_n_m < 0.0, "motoring");
    assert!(
        m.outputs().brake_force_n > 0.0,
        "engine braking alone is not -1 m/s²"
    );
    let mut resumed_at = None;
    for _ in 0..2000 {
        m.step(0.01).unwrap();
        if resumed_at.is_none() && m.outputs().fuel_rate_g_per_s > 0.0 {
            resumed_at = Some(m.outputs().vehicle_speed_m_per_s * 3.6);
        }
    }
    let v = resumed_at.expect("fuel resumes");
    assert!(
        (11.0..=18.0).contains(&v),
        "fuel resumes at {v} km/h (dyno: 11-18 km/h)"
    );
}

#[test]
fn achieved_acceleration_is_limited_by_the_powertrain() {
    let mut m = model_at(0.0);
    m.set_inputs(accel(8.0));
    m.step(1.0).unwrap();
    let a = m.outputs().vehicle_accel_m_per_s2;
    assert!(a > 2.0 && a < 6.0, "launch at full load: {a} m/s²");
    // 0-100 km/h of this vehicle class: 7-9 s.
    let mut t = 1.0;
    while m.outputs().vehicle_speed_m_per_s < 100.0 / 3.6 && t < 20.0 {
        m.step(0.01).unwrap();
        t += 0.01;
    }
    eprintln!("0-100 km/h in {t:.2} s");
    assert!((6.5..9.5).contains(&t), "0-100 km/h in {t} s");
    // Uphill 10 % at full demand reaches less than on the flat.
    let mut flat = model_at(20.0);
    let mut hill = model_at(20.0);
    flat.set_inputs(accel(5.0));
    hill.set_inputs(Inputs {
        road_grade_rad: 0.0997,
        ..accel(5.0)
    });
    flat.step(1.0).unwrap();
    hill.step(1.0).unwrap();
    assert!(hill.outputs().vehicle_speed_m_per_s < flat.outputs().vehicle_speed_m_per_s - 0.5);
}

#[test]
fn pedal_mode_drives_and_brakes() {
    let d = data();
    let mut p = Parameters::defaults(&d);
    p.pedal_mode = true;
    let mut m = VehicleModel::new(d, p).unwrap();
    m.set_inputs(Inputs {
        accelerator_pedal: 0.3,
        accel_demand_m_per_s2: -5.0,
        ..Inputs::default()
    });
    m.step(5.0).unwrap();
    let v = m.outputs().vehicle_speed_m_per_s;
    assert!(
        v > 3.0,
        "accel_demand is ignored in pedal mode, pedal drives: {v}"
    );
    m.set_inputs(Inputs {
        brake_pedal: 0.5,
        ..Inputs::default()
    });
    m.step(0.5).unwrap();
    assert!(m.outputs().vehicle_accel_m_per_s2 < -3.0);
    assert!((m.outputs().brake_force_n - 8000.0).abs() < 1e-9);
}

#[test]
fn any_step_length_gives_the_same_trajectory_on_the_internal_grid() {
    let mut a = model_at(10.0);
    let mut b = model_at(10.0);
    a.set_inputs(accel(0.5));
    b.set_inputs(accel(0.5));
    a.step(1.0).unwrap();
    for _ in 0..100 {
        b.step(0.01).unwrap();
    }
    assert!((a.outputs().distance_m - b.outputs().distance_m).abs() < 1e-9);
    // A remainder step is honoured: 0.0105 s = 10 internal steps + 0.5 ms.
    let mut c = model_at(10.0);
    c.step(0.0105).unwrap();
    assert!((c.time_s() - 0.0105).abs() < 1e-15);
    assert!((c.outputs().distance_m - 10.0 * 0.0105).abs() < 1e-3);
    assert!(c.step(0.0).is_err());
    assert!(c.step(f64::NAN).is_err());
    let _ = INTERNAL_STEP_S;
}

#[test]
fn bad_parameters_are_rejected() {
    let d = data();
    let mut p = Parameters::defaults(&d);
    p.mass_kg = -1.0;
    let err = VehicleModel::new(d.clone(), p).unwrap_err();
    assert!(err.to_string().contains("mass"));
    let mut p = Parameters::defaults(&d);
    p.wheel_radius_m = f64::NAN;
    assert!(VehicleModel::new(d, p).is_err());
}

#[test]
fn broken_vehicle_folders_are_reported_with_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let src = vdpt::bundled_vehicle_dir();
    for f in std::fs::read_dir(&src).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, dir.path().join(f.file_name().unwrap())).unwrap();
    }
    let toml = std::fs::read_to_string(dir.path().join("vehicle.toml")).unwrap();
    std::fs::write(
        dir.path().join("vehicle.toml"),
        toml.replace("mass_kg = 1644.0", "mass_kg = -3.0"),
    )
    .unwrap();
    let e = vdpt::VehicleData::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("body.mass_kg") && e.contains("> 0"), "{e}");
    std::fs::write(dir.path().join("vehicle.toml"), &toml).unwrap();
    std::fs::write(
        dir.path().join("torque_converter.csv"),
        "speed_ratio,torque_ratio\n0,2\n1,1\n",
    )
    .unwrap();
    let e = vdpt::VehicleData::load(dir.path()).unwrap_err().to_string();
    assert!(
        e.contains("torque_converter.csv") && e.contains("pump_torque_coeff_n_m_per_krpm2"),
        "{e}"
    );
}
