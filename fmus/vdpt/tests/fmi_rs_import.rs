//! The built shared libraries themselves (`libvdpt.so`, FMI 2.0, and `libvdpt_fmi3.so`, FMI 3.0,
//! both built fresh for this test: vdpt's own cdylib and its dev-dependency's), laid out as
//! unpacked FMUs and loaded through the `fmi` crate, the importer of the harness's native runtime
//! (harness/src/fmu/native.rs). The 3.0 description must parse, every symbol must resolve, and the
//! outputs must equal the 2.0 library's bit for bit.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport;
use std::path::{Path, PathBuf};
use vdpt::variables::{Causality, VARIABLES, VarType, by_name};

/// The shared library `name` next to this test binary (target/<profile>/deps/).
fn built_library(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let p = exe.parent().unwrap().join(name);
    assert!(
        p.is_file(),
        "{} not found: it is built with the test (crate-type cdylib)",
        p.display()
    );
    p
}

/// An unpacked FMU in a temporary folder: (folder, modelDescription.xml).
fn unpacked(library: &Path, platform: &str, xml: String) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("binaries").join(platform);
    std::fs::create_dir_all(&bin).unwrap();
    std::fs::copy(library, bin.join("vdpt.so")).unwrap();
    let res = dir.path().join("resources");
    for (rel, path) in
        vdpt::model_description::resource_files(&vdpt::bundled_vehicle_dir()).unwrap()
    {
        let to = res.join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::copy(path, to).unwrap();
    }
    std::fs::write(dir.path().join("modelDescription.xml"), &xml).unwrap();
    (dir, xml)
}

fn vr(name: &str) -> u32 {
    by_name(name).unwrap().value_reference
}

#[test]
fn fmi_crate_loads_both_libraries_and_their_outputs_are_bit_identical() {
    let data = vdpt::VehicleData::load(&vdpt::bundled_vehicle_dir()).unwrap();
    let (dir2, xml2) = unpacked(
        &built_library("libvdpt.so"),
        "linux64",
        vdpt::model_description::generate(&data).unwrap().0,
    );
    let (dir3, xml3) = unpacked(
        &built_library("libvdpt_fmi3.so"),
        vdpt_fmi3::model_description::PLATFORM_TUPLE,
        vdpt_fmi3::model_description::generate(&data).unwrap().0,
    );
    let import2 = Fmi2Import::new(dir2, &xml2).expect("2.0 description parses");
    let import3 = Fmi3Import::new(dir3, &xml3).expect("3.0 description parses");
    let mut a = import2.instantiate_cs("fmi2", false, false).unwrap();
    let mut b = import3
        .instantiate_cs("fmi3", false, false, false, false, &[])
        .expect("3.0 library loads (every symbol resolves) and instantiates");

    use fmi::fmi2::instance::{CoSimulation as _, Common as _};
    a.setup_experiment(None, 0.0, None).unwrap();
    a.enter_initialization_mode().unwrap();
    a.exit_initialization_mode().unwrap();
    b.enter_initialization_mode(None, 0.0, None).unwrap();
    b.exit_initialization_mode().unwrap();

    let outs: Vec<u32> = VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| v.value_reference)
        .collect();
    let inputs = [vr("accel_demand"), vr("road_grade")];
    let gear = [vr("gear")];
    let h = 0.01;
    let mut t = 0.0;
    for k in 0..3000 {
        // Accelerate, cruise, brake to a stop, on a rolling grade.
        let a_cmd = match k {
            0..1200 => 1.5,
            1200..2000 => 0.0,
            _ => -2.0,
        };
        let u = [a_cmd, 0.03 * (k as f64 / 200.0).sin()];
        a.set_real(&inputs, &u).unwrap();
        b.set_float64(&inputs, &u).unwrap();
        a.do_step(t, h, true).unwrap();
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        b.do_step(t, h, true, &mut ev, &mut term, &mut early, &mut last)
            .unwrap();
        t += h;
        assert!(!ev && !term && !early);
        assert!((last - t).abs() < 1e-9, "lastSuccessfulTime {last} vs {t}");
        let (mut y2, mut y3) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
        a.get_real(&outs, &mut y2).unwrap();
        b.get_float64(&outs, &mut y3).unwrap();
        let bits = |y: &[f64]| y.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&y2), bits(&y3), "outputs after step {k}");
        let (mut g2, mut g3) = ([0], [0]);
        a.get_integer(&gear, &mut g2).unwrap();
        b.get_int32(&gear, &mut g3).unwrap();
        assert_eq!(g2, g3, "gear after step {k}");
        if k == 1199 {
            assert!(y3[0] > 15.0, "accelerated to {} m/s", y3[0]);
        }
    }
    assert_eq!(b.terminate().is_ok(), a.terminate().is_ok());
}
