//! The FMI 3.0 export (crate `vdpt-fmi3`, fmus/vdpt/fmi3) against the FMI 2.0 one: both sets of
//! exported C functions are called exactly as an importer calls the shared libraries, on the same
//! inputs, and every output must be bit-identical; the two modelDescription.xml files must list
//! the same variables. Plus the 3.0 state machine, stubs and argument checks.

use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use vdpt::cycle::{DriverParams, SpeedTrace};
use vdpt::fmi2::types::*;
use vdpt::variables::{Causality, VARIABLES, VarType, by_name};
use vdpt_fmi3::types::*;

/// Log lines of one 3.0 instance: (status, category, message). The instance environment pointer
/// given at instantiation points to one of these.
type Log = Mutex<Vec<(i32, String, String)>>;

unsafe extern "C" fn logger3(
    env: Fmi3InstanceEnvironment,
    status: Fmi3Status,
    category: Fmi3String,
    message: Fmi3String,
) {
    // SAFETY: `env` is the `Log` passed at instantiation; the FMU passes NUL-terminated strings.
    let (log, cat, msg) = unsafe {
        (
            &*(env as *const Log),
            CStr::from_ptr(category),
            CStr::from_ptr(message),
        )
    };
    log.lock().unwrap().push((
        status,
        cat.to_string_lossy().into(),
        msg.to_string_lossy().into(),
    ));
}

fn vehicle_dir(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("vehicles")
        .join(name)
}

fn data(dir: &Path) -> vdpt::VehicleData {
    vdpt::VehicleData::load(dir).unwrap()
}

fn vr(name: &str) -> u32 {
    by_name(name).unwrap().value_reference
}

/// Value references of every Float64 output, in table order.
fn real_outputs() -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| v.value_reference)
        .collect()
}

/// An FMI 2.0 instance through vdpt's exported fmi2 functions.
struct Fmu2(Fmi2Component);

impl Fmu2 {
    fn new(dir: &Path) -> Self {
        let (_, guid) = vdpt::model_description::generate(&data(dir)).unwrap();
        let (name, guid) = (CString::new("fmi2").unwrap(), CString::new(guid).unwrap());
        let uri = CString::new(format!("file://{}", dir.display())).unwrap();
        let f = Fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        };
        // SAFETY: valid strings and callbacks.
        let c = unsafe {
            vdpt::fmi2::fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                uri.as_ptr(),
                &f,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(!c.is_null());
        Self(c)
    }

    fn init(&self, start_s: f64) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                vdpt::fmi2::fmi2SetupExperiment(self.0, 0, 0.0, start_s, 0, 0.0),
                FMI2_OK
            );
            assert_eq!(vdpt::fmi2::fmi2EnterInitializationMode(self.0), FMI2_OK);
            assert_eq!(vdpt::fmi2::fmi2ExitInitializationMode(self.0), FMI2_OK);
        }
    }

    fn set(&self, vrs: &[u32], x: &[f64]) -> i32 {
        // SAFETY: live instance; equal lengths.
        unsafe { vdpt::fmi2::fmi2SetReal(self.0, vrs.as_ptr(), vrs.len(), x.as_ptr()) }
    }

    fn get(&self, vrs: &[u32]) -> (Vec<f64>, i32) {
        let mut x = vec![0.0; vrs.len()];
        let mut gear = [0];
        let g = [vr("gear")];
        // SAFETY: live instance; equal lengths.
        unsafe {
            assert_eq!(
                vdpt::fmi2::fmi2GetReal(self.0, vrs.as_ptr(), vrs.len(), x.as_mut_ptr()),
                FMI2_OK
            );
            assert_eq!(
                vdpt::fmi2::fmi2GetInteger(self.0, g.as_ptr(), 1, gear.as_mut_ptr()),
                FMI2_OK
            );
        }
        (x, gear[0])
    }

    fn step(&self, t: f64, h: f64) -> i32 {
        // SAFETY: live instance.
        unsafe { vdpt::fmi2::fmi2DoStep(self.0, t, h, FMI2_TRUE) }
    }
}

impl Drop for Fmu2 {
    fn drop(&mut self) {
        // SAFETY: live instance, freed once.
        unsafe { vdpt::fmi2::fmi2FreeInstance(self.0) };
    }
}

/// An FMI 3.0 instance through vdpt-fmi3's exported fmi3 functions. The log is boxed so that the
/// environment pointer stays valid while the instance lives.
struct Fmu3 {
    c: Fmi3Instance,
    log: Box<Log>,
}

fn token(dir: &Path) -> String {
    vdpt_fmi3::model_description::generate(&data(dir))
        .unwrap()
        .1
}

impl Fmu3 {
    /// Instantiates with `token`; `None` when the FMU refuses (the log is returned then).
    fn try_new(dir: &Path, token: &str, event_mode_used: bool) -> Result<Self, Vec<String>> {
        let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
        let (name, token) = (CString::new("fmi3").unwrap(), CString::new(token).unwrap());
        let path = CString::new(format!("{}/", dir.display())).unwrap();
        // SAFETY: valid strings; the environment outlives the instance (dropped after it).
        let c = unsafe {
            vdpt_fmi3::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                false,
                event_mode_used,
                false,
                std::ptr::null(),
                0,
                &*log as *const Log as Fmi3InstanceEnvironment,
                Some(logger3),
                None,
            )
        };
        if c.is_null() {
            let lines = log.lock().unwrap().iter().map(|l| l.2.clone()).collect();
            return Err(lines);
        }
        Ok(Self { c, log })
    }

    fn new(dir: &Path) -> Self {
        Self::try_new(dir, &token(dir), false).unwrap()
    }

    fn init(&self, start_s: f64) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(
                vdpt_fmi3::fmi3EnterInitializationMode(self.c, false, 0.0, start_s, false, 0.0),
                FMI3_OK
            );
            assert_eq!(vdpt_fmi3::fmi3ExitInitializationMode(self.c), FMI3_OK);
        }
    }

    fn set(&self, vrs: &[u32], x: &[f64]) -> i32 {
        // SAFETY: live instance; equal lengths.
        unsafe { vdpt_fmi3::fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), x.as_ptr(), x.len()) }
    }

    fn get(&self, vrs: &[u32]) -> (Vec<f64>, i32) {
        let mut x = vec![0.0; vrs.len()];
        let mut gear = [0];
        let g = [vr("gear")];
        // SAFETY: live instance; equal lengths.
        unsafe {
            assert_eq!(
                vdpt_fmi3::fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), x.as_mut_ptr(), x.len()),
                FMI3_OK
            );
            assert_eq!(
                vdpt_fmi3::fmi3GetInt32(self.c, g.as_ptr(), 1, gear.as_mut_ptr(), 1),
                FMI3_OK
            );
        }
        (x, gear[0])
    }

    /// fmi3DoStep; returns (status, lastSuccessfulTime).
    fn step(&self, t: f64, h: f64) -> (i32, f64) {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: live instance; valid out-pointers.
        let s = unsafe {
            vdpt_fmi3::fmi3DoStep(
                self.c,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        assert!(!event && !terminate && !early, "no events, no early return");
        (s, last)
    }

    fn errors(&self, needle: &str) -> bool {
        self.log
            .lock()
            .unwrap()
            .iter()
            .any(|(s, _, m)| *s == FMI3_ERROR && m.contains(needle))
    }
}

impl Drop for Fmu3 {
    fn drop(&mut self) {
        // SAFETY: live instance, freed once.
        unsafe { vdpt_fmi3::fmi3FreeInstance(self.c) };
    }
}

/// Runs both FMUs side by side: `inputs(k, t, outputs)` gives the (value references, values) to
/// set before step `k`, `step(k)` the communication step size. Asserts bit-identity of every
/// output after every step and returns the number of steps and the final fuel mass [g].
fn run_side_by_side(
    dir: &Path,
    start_s: f64,
    n: usize,
    inputs: impl Fn(usize, f64, &[f64]) -> (Vec<u32>, Vec<f64>),
    step: impl Fn(usize) -> f64,
) -> (usize, f64) {
    let outs = real_outputs();
    let (a, b) = (Fmu2::new(dir), Fmu3::new(dir));
    a.init(start_s);
    b.init(start_s);
    let mut t = start_s;
    let (mut ya, ga) = a.get(&outs);
    let (yb, gb) = b.get(&outs);
    assert_eq!(bits(&ya), bits(&yb), "initial outputs");
    assert_eq!(ga, gb);
    for k in 0..n {
        let (vrs, x) = inputs(k, t, &ya);
        assert_eq!(a.set(&vrs, &x), FMI2_OK);
        assert_eq!(b.set(&vrs, &x), FMI3_OK);
        let h = step(k);
        assert_eq!(a.step(t, h), FMI2_OK, "2.0 step {k}");
        let (s, last) = b.step(t, h);
        assert_eq!(s, FMI3_OK, "3.0 step {k}");
        t += h;
        let mut last2 = f64::NAN;
        // SAFETY: live instance.
        unsafe {
            vdpt::fmi2::fmi2GetRealStatus(a.0, FMI2_LAST_SUCCESSFUL_TIME, &mut last2);
        }
        assert_eq!(
            last.to_bits(),
            last2.to_bits(),
            "lastSuccessfulTime at step {k}"
        );
        let (y2, g2) = a.get(&outs);
        let (y3, g3) = b.get(&outs);
        assert_eq!(bits(&y2), bits(&y3), "outputs after step {k} (t = {t})");
        assert_eq!(g2, g3, "gear after step {k}");
        ya = y2;
    }
    (
        n,
        ya[outs.iter().position(|&v| v == vr("fuel_mass")).unwrap()],
    )
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn udds_through_fmi2_and_fmi3_is_bit_identical() {
    // The harness's cycle driver (vdpt::cycle): a = dv_ref/dt + k_v (v_ref - v), 10 ms step, over
    // the whole UDDS (136 900 steps: launches, shifts, lock-up, fuel cut-off), with a slowly
    // varying grade on top so that the second input is exercised too.
    let trace = SpeedTrace::read_csv(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/cycles/udds.csv"),
    )
    .unwrap();
    let d = DriverParams::default();
    let h = d.command_step_s;
    let speed = real_outputs()
        .iter()
        .position(|&v| v == vr("vehicle_speed"))
        .unwrap();
    let t0 = trace.start_s();
    let n = ((trace.end_s() - t0) / h).round() as usize;
    let (steps, fuel_g) = run_side_by_side(
        &vehicle_dir("sedan"),
        t0,
        n,
        |k, t, y| {
            let t_ref = t0 + k as f64 * h;
            assert!((t - t_ref).abs() < 1e-6);
            let a = trace.accel(t_ref, h) + d.speed_gain_per_s * (trace.speed(t_ref) - y[speed]);
            let grade = 0.02 * (t_ref / 30.0).sin();
            (vec![vr("accel_demand"), vr("road_grade")], vec![a, grade])
        },
        |_| h,
    );
    assert_eq!(steps, 136_900);
    assert!(fuel_g > 400.0, "the run burnt fuel: {fuel_g} g");
}

#[test]
fn suv_pedal_schedule_with_uneven_steps_is_bit_identical() {
    // The SUV folder (pedal_mode = true): accelerate, coast, brake, repeat; communication steps
    // that are not whole 1 ms steps (the remainder path), 5000 steps.
    let (_, fuel_g) = run_side_by_side(
        &vehicle_dir("suv"),
        2.5,
        5_000,
        |k, _, _| {
            let phase = (k / 600) % 3;
            let (acc, brk) = match phase {
                0 => (0.2 + 0.1 * ((k % 600) as f64 / 600.0), 0.0),
                1 => (0.0, 0.0),
                _ => (0.0, 0.15),
            };
            (
                vec![vr("accelerator_pedal"), vr("brake_pedal")],
                vec![acc, brk],
            )
        },
        |k| [0.01, 0.0137, 0.005][k % 3],
    );
    assert!(fuel_g > 10.0, "the run burnt fuel: {fuel_g} g");
}

/// (name, value reference, type, causality, variability, initial, unit, min, max, start,
/// description) of every model variable of a parsed modelDescription.
type VarRow = [Option<String>; 11];

fn attr(n: roxmltree::Node, a: &str) -> Option<String> {
    n.attribute(a).map(str::to_owned)
}

fn variables_2_0(doc: &roxmltree::Document) -> Vec<VarRow> {
    doc.descendants()
        .filter(|n| n.has_tag_name("ScalarVariable"))
        .map(|sv| {
            let ty = sv.children().find(|c| c.is_element()).unwrap();
            let ty3 = match ty.tag_name().name() {
                "Real" => "Float64",
                "Integer" => "Int32",
                "Boolean" => "Boolean",
                other => panic!("unexpected 2.0 type {other}"),
            };
            [
                attr(sv, "name"),
                attr(sv, "valueReference"),
                Some(ty3.to_owned()),
                attr(sv, "causality"),
                attr(sv, "variability"),
                attr(sv, "initial"),
                attr(ty, "unit"),
                attr(ty, "min"),
                attr(ty, "max"),
                attr(ty, "start"),
                attr(sv, "description"),
            ]
        })
        .collect()
}

/// The 3.0 variables; a variable's unit is the `unit` of its `declaredType` (a `Float64Type`).
fn variables_3_0(doc: &roxmltree::Document) -> Vec<VarRow> {
    let unit_of_type = |t: &str| -> String {
        let ty = doc
            .descendants()
            .find(|n| n.has_tag_name("Float64Type") && n.attribute("name") == Some(t))
            .unwrap_or_else(|| panic!("declaredType '{t}' is not defined"));
        ty.attribute("unit").unwrap().to_owned()
    };
    let mv = doc
        .descendants()
        .find(|n| n.has_tag_name("ModelVariables"))
        .unwrap();
    mv.children()
        .filter(|n| n.is_element())
        .map(|v| {
            assert_eq!(
                v.attribute("unit"),
                None,
                "units come with the declared type"
            );
            [
                attr(v, "name"),
                attr(v, "valueReference"),
                Some(v.tag_name().name().to_owned()),
                attr(v, "causality"),
                attr(v, "variability"),
                attr(v, "initial"),
                v.attribute("declaredType").map(unit_of_type),
                attr(v, "min"),
                attr(v, "max"),
                attr(v, "start"),
                attr(v, "description"),
            ]
        })
        .collect()
}

fn units(doc: &roxmltree::Document) -> Vec<(String, Vec<(String, String)>)> {
    doc.descendants()
        .filter(|n| n.has_tag_name("Unit"))
        .map(|u| {
            let base = u.children().find(|c| c.has_tag_name("BaseUnit")).unwrap();
            let attrs = base
                .attributes()
                .map(|a| (a.name().to_owned(), a.value().to_owned()))
                .collect();
            (u.attribute("name").unwrap().to_owned(), attrs)
        })
        .collect()
}

#[test]
fn fmi3_model_description_is_well_formed_and_lists_the_2_0_variables() {
    for vehicle in ["sedan", "suv"] {
        let d = data(&vehicle_dir(vehicle));
        let (x2, guid) = vdpt::model_description::generate(&d).unwrap();
        let (x3, token) = vdpt_fmi3::model_description::generate(&d).unwrap();
        let doc2 = roxmltree::Document::parse(&x2).unwrap();
        let doc3 = roxmltree::Document::parse(&x3).expect("3.0 XML well-formed");
        let root = doc3.root_element();
        assert_eq!(root.tag_name().name(), "fmiModelDescription");
        assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
        assert_eq!(root.attribute("instantiationToken"), Some(token.as_str()));
        assert_eq!(root.attribute("guid"), None);
        assert_ne!(
            token, guid,
            "{vehicle}: a 3.0 token differs from the 2.0 GUID"
        );
        let cs = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .unwrap();
        assert_eq!(
            cs.attribute("modelIdentifier"),
            Some(d.spec.model_identifier())
        );
        assert!(!x3.contains("ScalarVariable"), "no 2.0 elements");

        // Same variables, in the same order, with the same attributes; 3.0 adds the one
        // independent variable it requires (`time`, value reference 0, unit s).
        let (v2, mut v3) = (variables_2_0(&doc2), variables_3_0(&doc3));
        let time = v3.remove(0);
        assert_eq!(time[0].as_deref(), Some("time"));
        assert_eq!(time[1].as_deref(), Some("0"));
        assert_eq!(time[3].as_deref(), Some("independent"));
        assert_eq!(time[6].as_deref(), Some("s"));
        assert_eq!(v2.len(), VARIABLES.len());
        assert_eq!(
            v2, v3,
            "{vehicle}: variables of the 2.0 and the 3.0 description"
        );
        // The variable names the harness maps (harness/data/vdpt.map.toml) are the table's.
        for (row, v) in v3.iter().zip(VARIABLES) {
            assert_eq!(row[0].as_deref(), Some(v.name));
        }

        // Same units (3.0 adds `s` for `time`).
        let (u2, mut u3) = (units(&doc2), units(&doc3));
        let s = u3.iter().position(|(n, _)| n == "s").unwrap();
        assert_eq!(u3.remove(s).1, vec![("s".to_owned(), "1".to_owned())]);
        assert_eq!(u2, u3);

        // ModelStructure: 2.0 indices → value references; 3.0 names value references.
        let index_to_vr: Vec<String> = v2.iter().map(|r| r[1].clone().unwrap()).collect();
        let list2 = |tag: &str| -> Vec<String> {
            let parent = doc2.descendants().find(|n| n.has_tag_name(tag)).unwrap();
            parent
                .children()
                .filter(|n| n.has_tag_name("Unknown"))
                .map(|n| {
                    let k: usize = n.attribute("index").unwrap().parse().unwrap();
                    index_to_vr[k - 1].clone()
                })
                .collect()
        };
        let list3 = |tag: &str| -> Vec<String> {
            doc3.descendants()
                .filter(|n| n.has_tag_name(tag))
                .map(|n| n.attribute("valueReference").unwrap().to_owned())
                .collect()
        };
        assert_eq!(list2("Outputs"), list3("Output"));
        assert_eq!(list2("InitialUnknowns"), list3("InitialUnknown"));
        assert!(!list3("Output").is_empty());
    }
}

#[test]
fn wrong_token_missing_resources_and_other_interface_types_give_no_instance() {
    let dir = vehicle_dir("sedan");
    let e = Fmu3::try_new(&dir, "{00000000-0000-0000-0000-000000000000}", false).err();
    assert!(e.unwrap().iter().any(|m| m.contains("does not match")));
    // The 2.0 GUID is not a 3.0 token.
    let (_, guid) = vdpt::model_description::generate(&data(&dir)).unwrap();
    assert!(Fmu3::try_new(&dir, &guid, false).is_err());
    let e = Fmu3::try_new(Path::new("/nonexistent/resources"), &token(&dir), false).err();
    assert!(e.unwrap().iter().any(|m| m.contains("vehicle.toml")));
    let log: Box<Log> = Box::new(Mutex::new(Vec::new()));
    let env = &*log as *const Log as Fmi3InstanceEnvironment;
    let tok = CString::new(token(&dir)).unwrap();
    let path = CString::new(dir.display().to_string()).unwrap();
    // SAFETY: valid strings; `log` outlives the calls.
    unsafe {
        assert!(
            vdpt_fmi3::fmi3InstantiateModelExchange(
                c"me".as_ptr(),
                tok.as_ptr(),
                path.as_ptr(),
                false,
                false,
                env,
                Some(logger3)
            )
            .is_null()
        );
        assert!(
            vdpt_fmi3::fmi3InstantiateScheduledExecution(
                c"se".as_ptr(),
                tok.as_ptr(),
                path.as_ptr(),
                false,
                false,
                env,
                Some(logger3),
                None,
                None,
                None
            )
            .is_null()
        );
        assert!(
            vdpt_fmi3::fmi3InstantiateCoSimulation(
                c"".as_ptr(),
                tok.as_ptr(),
                path.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                Some(logger3),
                None
            )
            .is_null()
        );
    }
    let lines = log.lock().unwrap();
    assert!(
        lines
            .iter()
            .any(|l| l.2.contains("Model Exchange is not supported"))
    );
    assert!(
        lines
            .iter()
            .any(|l| l.2.contains("Scheduled Execution is not supported"))
    );
    assert!(lines.iter().any(|l| l.2.contains("instanceName")));
    assert!(
        lines
            .iter()
            .all(|l| l.0 == FMI3_ERROR && l.1 == "logStatusError")
    );
}

#[test]
fn state_machine_event_mode_and_argument_checks() {
    let dir = vehicle_dir("sedan");
    let f = Fmu3::try_new(&dir, &token(&dir), true).unwrap();
    let c = f.c;
    let v = [vr("vehicle_speed")];
    let mut x = [0.0];
    // SAFETY: live instance; every pointer valid unless testing the null checks.
    unsafe {
        assert_eq!(
            f.step(0.0, 0.01).0,
            FMI3_ERROR,
            "doStep before initialisation"
        );
        assert!(f.errors("fmi3DoStep is not allowed in state Instantiated"));
        assert_eq!(
            vdpt_fmi3::fmi3GetFloat64(c, v.as_ptr(), 1, x.as_mut_ptr(), 1),
            FMI3_ERROR
        );
        assert!(f.errors("before fmi3EnterInitializationMode"));
        // Parameters are readable and settable now; nValues must match.
        let m = [vr("mass")];
        assert_eq!(
            vdpt_fmi3::fmi3SetFloat64(c, m.as_ptr(), 1, [1600.0].as_ptr(), 2),
            FMI3_ERROR
        );
        assert!(f.errors("nValues = 2 differs from nValueReferences = 1"));
        assert_eq!(f.set(&m, &[1600.0]), FMI3_OK);
        assert_eq!(
            vdpt_fmi3::fmi3GetFloat64(c, m.as_ptr(), 1, x.as_mut_ptr(), 1),
            FMI3_OK
        );
        assert_eq!(x[0], 1600.0);
        assert_eq!(f.set(&[vr("accelerator_pedal")], &[1.5]), FMI3_ERROR);
        assert!(f.errors("outside [0, 1]"));
        assert_eq!(f.set(&[vr("vehicle_speed")], &[1.0]), FMI3_ERROR);
        assert!(f.errors("is an output"));
        assert_eq!(f.set(&[0], &[1.0]), FMI3_ERROR);
        assert!(f.errors("independent variable"));
        assert_eq!(f.set(&[999], &[1.0]), FMI3_ERROR);
        assert!(f.errors("no Float64 variable has value reference 999"));

        assert_eq!(
            vdpt_fmi3::fmi3EnterInitializationMode(c, false, 0.0, 5.0, false, 0.0),
            FMI3_OK
        );
        assert_eq!(vdpt_fmi3::fmi3ExitInitializationMode(c), FMI3_OK);
        // eventModeUsed = true: Event Mode first; no discrete states to update.
        assert_eq!(f.step(5.0, 0.01).0, FMI3_ERROR);
        assert!(f.errors("not allowed in state EventMode"));
        let mut flags = [true; 5];
        let mut next = f64::NAN;
        let [a, b, cc, d, e] = &mut flags;
        assert_eq!(
            vdpt_fmi3::fmi3UpdateDiscreteStates(c, a, b, cc, d, e, &mut next),
            FMI3_OK
        );
        assert_eq!(flags, [false; 5]);
        assert_eq!(vdpt_fmi3::fmi3EnterStepMode(c), FMI3_OK);
        assert_eq!(f.set(&[vr("accel_demand")], &[1.0]), FMI3_OK);
        assert_eq!(
            f.set(&m, &[1700.0]),
            FMI3_ERROR,
            "fixed parameter after init"
        );
        assert!(f.errors("fixed parameter"));
        let (s, last) = f.step(5.0, 0.25);
        assert_eq!((s, last), (FMI3_OK, 5.25));
        assert_eq!(f.step(5.0, 0.01).0, FMI3_ERROR, "wrong communication point");
        assert!(f.errors("differs from the FMU time"));
        assert_eq!(f.step(5.25, -1.0).0, FMI3_ERROR);
        let (mut ev, mut te, mut er) = (false, false, false);
        assert_eq!(
            vdpt_fmi3::fmi3DoStep(
                c,
                5.25,
                0.01,
                true,
                &mut ev,
                &mut te,
                &mut er,
                std::ptr::null_mut()
            ),
            FMI3_ERROR
        );
        assert!(f.errors("must not be null"));
        // The independent variable reads back as the FMU time.
        assert_eq!(
            vdpt_fmi3::fmi3GetFloat64(c, [0].as_ptr(), 1, x.as_mut_ptr(), 1),
            FMI3_OK
        );
        assert_eq!(x[0], 5.25);
        assert_eq!(vdpt_fmi3::fmi3EnterEventMode(c), FMI3_OK);
        assert_eq!(vdpt_fmi3::fmi3EnterStepMode(c), FMI3_OK);
        assert_eq!(vdpt_fmi3::fmi3EnterStepMode(c), FMI3_ERROR);

        // Types the FMU has none of, and the unsupported functions: fmi3Error with a reason.
        let mut i8s = [0i8];
        assert_eq!(
            vdpt_fmi3::fmi3GetInt8(c, [1].as_ptr(), 1, i8s.as_mut_ptr(), 1),
            FMI3_ERROR
        );
        assert!(f.errors("no Int8 variable has value reference 1"));
        assert_eq!(
            vdpt_fmi3::fmi3GetInt8(c, std::ptr::null(), 0, i8s.as_mut_ptr(), 0),
            FMI3_OK
        );
        let mut state: Fmi3FmuState = std::ptr::null_mut();
        assert_eq!(vdpt_fmi3::fmi3GetFMUState(c, &mut state), FMI3_ERROR);
        assert!(f.errors("fmi3GetFMUState is not supported: canGetAndSetFMUState = false"));
        assert_eq!(vdpt_fmi3::fmi3SetTime(c, 1.0), FMI3_ERROR);
        assert!(f.errors("fmi3SetTime is not supported: Model Exchange"));
        assert_eq!(vdpt_fmi3::fmi3EnterConfigurationMode(c), FMI3_ERROR);
        assert_eq!(vdpt_fmi3::fmi3EvaluateDiscreteStates(c), FMI3_ERROR);
        let mut dv = [0.0];
        assert_eq!(
            vdpt_fmi3::fmi3GetOutputDerivatives(c, v.as_ptr(), 1, [1].as_ptr(), dv.as_mut_ptr(), 1),
            FMI3_ERROR
        );
        // Null instance.
        assert_eq!(vdpt_fmi3::fmi3Terminate(std::ptr::null_mut()), FMI3_ERROR);
        assert_eq!(
            vdpt_fmi3::fmi3GetFloat64(std::ptr::null_mut(), v.as_ptr(), 1, x.as_mut_ptr(), 1),
            FMI3_ERROR
        );
        vdpt_fmi3::fmi3FreeInstance(std::ptr::null_mut());

        assert_eq!(vdpt_fmi3::fmi3Terminate(c), FMI3_OK);
        assert_eq!(f.step(5.25, 0.01).0, FMI3_ERROR);
        assert_eq!(vdpt_fmi3::fmi3Reset(c), FMI3_OK);
        assert_eq!(
            vdpt_fmi3::fmi3GetFloat64(c, m.as_ptr(), 1, x.as_mut_ptr(), 1),
            FMI3_OK
        );
        assert_eq!(
            x[0],
            vdpt::Parameters::defaults(&data(&dir)).mass_kg,
            "reset restores the defaults"
        );
        assert_eq!(
            CStr::from_ptr(vdpt_fmi3::fmi3GetVersion())
                .to_str()
                .unwrap(),
            "3.0"
        );
    }
}

#[test]
fn reset_then_rerun_repeats_the_outputs_bit_for_bit() {
    let f = Fmu3::new(&vehicle_dir("sedan"));
    let outs = real_outputs();
    let run = || {
        f.init(0.0);
        assert_eq!(f.set(&[vr("accel_demand")], &[1.2]), FMI3_OK);
        let mut t = 0.0;
        for _ in 0..1000 {
            assert_eq!(f.step(t, 0.01).0, FMI3_OK);
            t += 0.01;
        }
        f.get(&outs)
    };
    let (a, ga) = run();
    // SAFETY: live instance.
    assert_eq!(unsafe { vdpt_fmi3::fmi3Reset(f.c) }, FMI3_OK);
    let (b, gb) = run();
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(ga, gb);
    assert!(a[0] > 10.0, "accelerated: {a:?}");
}

#[test]
fn debug_logging_sends_events_only_when_enabled() {
    let f = Fmu3::new(&vehicle_dir("sedan"));
    f.init(0.0);
    let count = || {
        f.log
            .lock()
            .unwrap()
            .iter()
            .filter(|l| l.1 == "logEvents")
            .count()
    };
    assert_eq!(f.set(&[vr("accel_demand")], &[2.0]), FMI3_OK);
    let mut t = 0.0;
    for _ in 0..300 {
        f.step(t, 0.01);
        t += 0.01;
    }
    assert_eq!(count(), 0, "logging off at instantiation");
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: live instance, valid strings.
    unsafe {
        assert_eq!(
            vdpt_fmi3::fmi3SetDebugLogging(f.c, true, 1, cats.as_ptr()),
            FMI3_OK
        );
        let bad = [c"logNope".as_ptr()];
        assert_eq!(
            vdpt_fmi3::fmi3SetDebugLogging(f.c, true, 1, bad.as_ptr()),
            FMI3_ERROR
        );
    }
    assert!(f.errors("unknown log category 'logNope'"));
    for _ in 0..500 {
        f.step(t, 0.01);
        t += 0.01;
    }
    assert!(count() > 0, "gear shifts logged under logEvents");
    assert!(
        f.log
            .lock()
            .unwrap()
            .iter()
            .any(|l| l.2.contains("gear 2 -> 3") || l.2.contains("gear 3 -> 4"))
    );
}
