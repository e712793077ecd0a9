//! Calibration against the ANL chassis-dynamometer data (1 Hz: time_s, fuel_flow_cc_per_s, speed_mph).
//!
//!   cargo run --release -p vdpt --example calibrate -- /work/shared/reference/dyno [--vehicle DIR]
//!
//! 1. Drives the model along the dyno's own measured speed (the speed-following driver of
//!    `vdpt::cycle`), so that model and dyno fuel can be compared second by second.
//! 2. Splits the model's fuel rate into the two Willans terms of the construction,
//!    `fuel = (1/η_i) · X_load + (s_f/η_i) · X_friction` with
//!    `X_load = λ/κ (bmep + pmep) V_d n / (120 LHV)`, `X_friction = λ/κ fmep₀(n) V_d n / (120 LHV)`,
//!    integrates both over 10 s windows and fits 1/η_i and s_f/η_i by weighted linear least
//!    squares to the dyno fuel of the same windows (both cycles together, each window weighted by
//!    1/(its cycle's mean window fuel)² so that city and highway count alike; fuel-cut time
//!    enters with X = 0).
//! 3. Prints the fit, the cycle totals and the idle and fuel cut-off behaviour of model and dyno.
//!
//! The fit is printed, not written: copy eta_indicated / fmep_scale into vehicle.toml and run
//! build_engine_map (the README records the values used).

use std::path::{Path, PathBuf};
use vdpt::csv_table::CsvTable;
use vdpt::cycle::{MPH_M_PER_S, SpeedTrace};
use vdpt::engine_map_construction::{EngineFacts, willans_terms};
use vdpt::{Inputs, Parameters, VehicleData, VehicleModel};

const WINDOW_S: usize = 10;
const STEP_S: f64 = 0.01;

struct Dyno {
    time_s: Vec<f64>,
    fuel_g_per_s: Vec<f64>,
    speed_m_per_s: Vec<f64>,
}

fn read_dyno(path: &Path, density_kg_per_l: f64) -> Result<Dyno, Box<dyn std::error::Error>> {
    let t = CsvTable::read(path)?;
    Ok(Dyno {
        time_s: t.column("time_s", path)?.iter().map(|x| x.abs()).collect(),
        fuel_g_per_s: t
            .column("fuel_flow_cc_per_s", path)?
            .iter()
            .map(|q| q * density_kg_per_l)
            .collect(),
        speed_m_per_s: t
            .column("speed_mph", path)?
            .iter()
            .map(|v| (v * MPH_M_PER_S).max(0.0))
            .collect(),
    })
}

/// Per second: model fuel [g], X_load, X_friction [g at η_i = 1, s_f = 1], speed, fuel-cut flag.
struct ModelSeconds {
    fuel_g: Vec<f64>,
    x_load: Vec<f64>,
    x_fric: Vec<f64>,
    speed: Vec<f64>,
}

fn run_model(data: &VehicleData, trace: &SpeedTrace) -> ModelSeconds {
    let spec = data.spec.clone();
    let c = spec
        .engine_map_construction
        .clone()
        .expect("construction parameters");
    let fl = &data.engine.full_load;
    let mut p = Parameters::defaults(data);
    p.initial_speed_m_per_s = trace.speed(trace.start_s());
    let mut m = VehicleModel::new(data.clone(), p).expect("valid parameters");
    let n_sec = (trace.end_s() - trace.start_s()).round() as usize;
    let per_sec = (1.0 / STEP_S).round() as usize;
    let mut out = ModelSeconds {
        fuel_g: vec![],
        x_load: vec![],
        x_fric: vec![],
        speed: vec![],
    };
    let facts = EngineFacts {
        displacement_l: spec.engine.displacement_l,
        max_speed_rpm: spec.engine.max_speed_rpm,
        fuel_lhv_j_per_g: spec.engine.fuel_lhv_j_per_g,
        full_load: fl,
    };
    for s in 0..n_sec {
        let (mut f, mut xl, mut xf) = (0.0, 0.0, 0.0);
        for k in 0..per_sec {
            let t = trace.start_s() + (s * per_sec + k) as f64 * STEP_S;
            let v = m.outputs().vehicle_speed_m_per_s;
            let a = trace.accel(t, STEP_S) + (trace.speed(t) - v);
            m.set_inputs(Inputs {
                accel_demand_m_per_s2: a,
                ..Inputs::default()
            });
            let f0 = m.outputs().fuel_mass_g;
            m.step(STEP_S).expect("positive step");
            let o = *m.outputs();
            f += o.fuel_mass_g - f0;
            if o.fuel_rate_g_per_s > 0.0 {
                let w = willans_terms(&c, &facts, o.engine_speed_rpm, o.engine_torque_n_m);
                // p_closed stays at its literature value: a three-term fit that also frees it is
                // ill-conditioned on this data (friction and pumping terms are nearly collinear).
                xl += (w.brake + c.pmep_closed_kpa * w.pumping) * STEP_S;
                xf += w.friction * STEP_S;
            }
        }
        out.fuel_g.push(f);
        out.x_load.push(xl);
        out.x_fric.push(xf);
        out.speed.push(m.outputs().vehicle_speed_m_per_s);
    }
    out
}

fn idle_fuel(data: &VehicleData) -> f64 {
    let mut m = VehicleModel::with_defaults(data.clone()).expect("defaults");
    m.step(10.0).expect("step");
    let f0 = m.outputs().fuel_mass_g;
    m.step(60.0).expect("step");
    (m.outputs().fuel_mass_g - f0) / 60.0
}

/// Dyno or model idle fuel: mean over seconds at standstill at least 5 s into a stop.
fn standstill_fuel(speed: &[f64], fuel: &[f64]) -> (f64, usize) {
    let mut sum = 0.0;
    let mut n = 0;
    let mut still = 0;
    for (v, f) in speed.iter().zip(fuel) {
        if *v < 0.05 {
            still += 1
        } else {
            still = 0
        }
        if still > 5 {
            sum += f;
            n += 1;
        }
    }
    (sum / n.max(1) as f64, n)
}

/// Fraction of decelerating seconds (a < −0.3 m/s², v > 18 km/h) with fuel < 0.02 g/s, and the
/// median speed at which fuelling resumes on approaches to a stop [km/h].
fn fuel_cut_stats(speed: &[f64], fuel: &[f64]) -> (f64, usize, f64) {
    let (mut cut, mut dec) = (0, 0);
    let mut resumes = Vec::new();
    let mut in_cut = false;
    for k in 1..speed.len().saturating_sub(1) {
        let a = (speed[k + 1] - speed[k - 1]) / 2.0;
        if a < -0.3 && speed[k] > 5.0 {
            dec += 1;
            if fuel[k] < 0.02 {
                cut += 1;
            }
        }
        if fuel[k] < 0.02 && speed[k] > 3.0 && a < -0.2 {
            in_cut = true;
        } else if in_cut && fuel[k] >= 0.05 {
            in_cut = false;
            if a < -0.2 && speed[k] < 8.0 {
                resumes.push(speed[k] * 3.6);
            }
        }
    }
    resumes.sort_by(|a, b| a.total_cmp(b));
    let med = resumes.get(resumes.len() / 2).copied().unwrap_or(f64::NAN);
    (cut as f64 / dec.max(1) as f64, dec, med)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut dyno_dir = PathBuf::from("/work/shared/reference/dyno");
    let mut vehicle = vdpt::bundled_vehicle_dir();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--vehicle" => vehicle = PathBuf::from(args.next().ok_or("--vehicle needs a folder")?),
            _ => dyno_dir = PathBuf::from(a),
        }
    }
    let data = VehicleData::load(&vehicle)?;
    let rho = data.engine.fuel_density_kg_per_l;
    let c = data
        .spec
        .engine_map_construction
        .clone()
        .ok_or("no [engine_map_construction]")?;
    let mut rows: Vec<([f64; 2], f64, f64)> = Vec::new(); // (X terms, dyno fuel, weight) per window
    println!(
        "current construction: eta_indicated = {}, fmep_scale = {}",
        c.eta_indicated, c.fmep_scale
    );
    for name in ["camry2018_udds_hot.csv", "camry2018_hwfet_x2.csv"] {
        let dyno = read_dyno(&dyno_dir.join(name), rho)?;
        let trace = SpeedTrace::new(dyno.time_s.clone(), dyno.speed_m_per_s.clone())?;
        let ms = run_model(&data, &trace);
        let n = ms.fuel_g.len().min(dyno.fuel_g_per_s.len() - 1);
        // Dyno fuel of second s: the flow sample at the end of that second.
        let dyno_s: Vec<f64> = (0..n).map(|s| dyno.fuel_g_per_s[s + 1]).collect();
        // Relative least squares: each window weighted by 1 / (mean window fuel of its cycle)²,
        // so that the city and highway cycles count alike.
        let windows = n / WINDOW_S;
        let mean_fuel = dyno_s[..windows * WINDOW_S].iter().sum::<f64>() / windows as f64;
        for w in 0..windows {
            let r = w * WINDOW_S..(w + 1) * WINDOW_S;
            rows.push((
                [
                    ms.x_load[r.clone()].iter().sum(),
                    ms.x_fric[r.clone()].iter().sum(),
                ],
                dyno_s[r].iter().sum(),
                1.0 / (mean_fuel * mean_fuel),
            ));
        }
        // Model vs dyno fuel by driving regime (per second: standstill, accelerating, cruising,
        // decelerating; by speed).
        let mut bins = [(0.0, 0.0, 0usize); 6];
        let names = [
            "standstill",
            "accel <40 km/h",
            "accel >40 km/h",
            "cruise <60 km/h",
            "cruise >60 km/h",
            "decel",
        ];
        let (dv, mf) = (&dyno.speed_m_per_s, &ms.fuel_g);
        for (k, (&model_g, &dyno_g)) in mf.iter().zip(&dyno_s).enumerate().take(n - 1).skip(1) {
            // Dyno second k ends at sample k + 1.
            let v = dv[k + 1];
            let a = (dv[k + 2] - dv[k]) / 2.0;
            let b = if v < 0.1 {
                0
            } else if a > 0.25 {
                if v < 11.1 { 1 } else { 2 }
            } else if a > -0.25 {
                if v < 16.7 { 3 } else { 4 }
            } else {
                5
            };
            bins[b].0 += model_g;
            bins[b].1 += dyno_g;
            bins[b].2 += 1;
        }
        for (b, nm) in bins.iter().zip(names) {
            println!(
                "  {nm:<16} {:4} s  model {:7.1} g  dyno {:7.1} g  ({:+.1} %)",
                b.2,
                b.0,
                b.1,
                100.0 * (b.0 / b.1 - 1.0)
            );
        }
        let fuel_model: f64 = ms.fuel_g[..n].iter().sum();
        let fuel_dyno: f64 = dyno_s.iter().sum();
        let dist: f64 = dyno.speed_m_per_s.iter().sum();
        let (idle_m, _) = standstill_fuel(&ms.speed[..n], &ms.fuel_g[..n]);
        let (idle_d, idle_n) = standstill_fuel(&dyno.speed_m_per_s[1..=n], &dyno_s);
        let (cut_m, dec_m, res_m) = fuel_cut_stats(&ms.speed[..n], &ms.fuel_g[..n]);
        let (cut_d, dec_d, res_d) = fuel_cut_stats(&dyno.speed_m_per_s[1..=n], &dyno_s);
        println!("\n{name}: {n} s, {:.0} m driven on the dyno", dist);
        println!(
            "  fuel            model {fuel_model:.1} g   dyno {fuel_dyno:.1} g   ({:+.1} %)",
            100.0 * (fuel_model / fuel_dyno - 1.0)
        );
        for q in [0.25, 0.5, 0.75] {
            let k = ((n as f64) * q) as usize;
            let fm: f64 = ms.fuel_g[..k].iter().sum();
            let fd: f64 = dyno_s[..k].iter().sum();
            println!(
                "  cumulative @{:>4.0} s  model {fm:7.1} g   dyno {fd:7.1} g   ({:+.1} %)",
                k as f64,
                100.0 * (fm / fd - 1.0)
            );
        }
        println!("  standstill fuel model {idle_m:.3} g/s   dyno {idle_d:.3} g/s ({idle_n} s)");
        println!(
            "  fuel cut on decel  model {:.0} % of {dec_m} s   dyno {:.0} % of {dec_d} s",
            100.0 * cut_m,
            100.0 * cut_d
        );
        println!("  fuel resumes at    model {res_m:.1} km/h   dyno {res_d:.1} km/h (median)");
    }
    // Weighted least squares for (1/η_i, s_f/η_i): 2 × 2 normal equations.
    let (mut s11, mut s12, mut s22, mut s1y, mut s2y) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (x, y, w) in &rows {
        s11 += w * x[0] * x[0];
        s12 += w * x[0] * x[1];
        s22 += w * x[1] * x[1];
        s1y += w * x[0] * y;
        s2y += w * x[1] * y;
    }
    let det = s11 * s22 - s12 * s12;
    let coef = [(s1y * s22 - s2y * s12) / det, (s11 * s2y - s12 * s1y) / det];
    let eta = 1.0 / coef[0];
    let scale = coef[1] / coef[0];
    let predict = |x: &[f64; 2]| coef[0] * x[0] + coef[1] * x[1];
    let rss: f64 = rows.iter().map(|(x, y, _)| (predict(x) - y).powi(2)).sum();
    let tss: f64 = {
        let mean = rows.iter().map(|r| r.1).sum::<f64>() / rows.len() as f64;
        rows.iter().map(|r| (r.1 - mean).powi(2)).sum()
    };
    println!(
        "\nweighted least-squares fit over {} windows of {WINDOW_S} s: eta_indicated = {eta:.4}, fmep_scale = {scale:.4}, R^2 = {:.4}, rms residual {:.3} g per window",
        rows.len(),
        1.0 - rss / tss,
        (rss / rows.len() as f64).sqrt()
    );
    println!(
        "warm idle fuel (model, standstill in D, 60 s): {:.4} g/s = {:.3} L/h",
        idle_fuel(&data),
        idle_fuel(&data) * 3.6 / rho
    );
    Ok(())
}
