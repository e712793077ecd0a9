//! The exported FMI 2.0 functions, called through the rlib exactly as an importer would call the
//! shared library: bad calls must return fmi2Error (and log), never crash.

use std::ffi::{CStr, CString, c_char};
use std::sync::Mutex;
use vdpt::fmi2::types::*;
use vdpt::fmi2::*;
use vdpt::variables::by_name;

/// Log lines received by the test logger: (status, category, message).
static LOG: Mutex<Vec<(i32, String, String)>> = Mutex::new(Vec::new());

/// A logger with the fixed arguments of fmi2CallbackLogger plus the first variadic one. The FMU
/// always calls the logger with the format "%s" and exactly one string argument; on x86-64 SysV a
/// variadic call passes these in the same registers as this non-variadic signature.
unsafe extern "C" fn logger(
    _env: Fmi2ComponentEnvironment,
    _name: Fmi2String,
    status: Fmi2Status,
    category: Fmi2String,
    format: Fmi2String,
    arg: *const c_char,
) {
    // SAFETY: the FMU passes NUL-terminated strings.
    let (cat, fmt, msg) = unsafe {
        (
            CStr::from_ptr(category),
            CStr::from_ptr(format),
            CStr::from_ptr(arg),
        )
    };
    assert_eq!(fmt.to_str().unwrap(), "%s");
    LOG.lock().unwrap().push((
        status,
        cat.to_string_lossy().into(),
        msg.to_string_lossy().into(),
    ));
}

fn callbacks() -> Fmi2CallbackFunctions {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: see `logger`: ABI-compatible for the "%s" + one string calls the FMU makes.
    let logger: Fmi2CallbackLogger = Some(unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(
                Fmi2ComponentEnvironment,
                Fmi2String,
                Fmi2Status,
                Fmi2String,
                Fmi2String,
                *const c_char,
            ),
            unsafe extern "C" fn(
                Fmi2ComponentEnvironment,
                Fmi2String,
                Fmi2Status,
                Fmi2String,
                Fmi2String,
                ...
            ),
        >(logger)
    });
    #[cfg(not(target_arch = "x86_64"))]
    let logger: Fmi2CallbackLogger = None;
    Fmi2CallbackFunctions {
        logger,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn guid() -> String {
    let data = vdpt::VehicleData::load(&vdpt::bundled_vehicle_dir()).unwrap();
    vdpt::model_description::generate(&data).unwrap().1
}

fn resource_uri() -> CString {
    CString::new(format!("file://{}", vdpt::bundled_vehicle_dir().display())).unwrap()
}

fn instantiate(guid: &str, f: &Fmi2CallbackFunctions) -> Fmi2Component {
    let name = CString::new("test").unwrap();
    let g = CString::new(guid).unwrap();
    let uri = resource_uri();
    // SAFETY: valid strings and callbacks.
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            uri.as_ptr(),
            f,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    }
}

fn vr(name: &str) -> u32 {
    by_name(name).unwrap().value_reference
}

fn logged(needle: &str) -> bool {
    LOG.lock()
        .unwrap()
        .iter()
        .any(|(s, _, m)| *s == FMI2_ERROR && m.contains(needle))
}

#[test]
fn null_instance_and_null_arrays_are_errors() {
    let v = [0u32];
    let mut x = [0.0];
    // SAFETY: exercising the null checks.
    unsafe {
        assert_eq!(
            fmi2DoStep(std::ptr::null_mut(), 0.0, 0.01, FMI2_TRUE),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2GetReal(std::ptr::null_mut(), v.as_ptr(), 1, x.as_mut_ptr()),
            FMI2_ERROR
        );
        assert_eq!(fmi2Terminate(std::ptr::null_mut()), FMI2_ERROR);
        fmi2FreeInstance(std::ptr::null_mut());
    }
    let f = callbacks();
    let c = instantiate(&guid(), &f);
    assert!(!c.is_null());
    // SAFETY: live instance; null value arrays with nvr > 0 are rejected.
    unsafe {
        assert_eq!(
            fmi2GetReal(c, v.as_ptr(), 1, std::ptr::null_mut()),
            FMI2_ERROR
        );
        assert_eq!(fmi2SetReal(c, std::ptr::null(), 1, x.as_ptr()), FMI2_ERROR);
        assert_eq!(
            fmi2GetReal(c, std::ptr::null(), 0, std::ptr::null_mut()),
            FMI2_OK
        );
        fmi2FreeInstance(c);
    }
    // SAFETY: null callbacks → null instance.
    let c = unsafe {
        let g = CString::new(guid()).unwrap();
        let uri = resource_uri();
        fmi2Instantiate(
            c"x".as_ptr(),
            FMI2_CO_SIMULATION,
            g.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn wrong_guid_type_or_resources_give_no_instance() {
    let f = callbacks();
    assert!(instantiate("{00000000-0000-0000-0000-000000000000}", &f).is_null());
    assert!(logged("does not match"));
    let name = CString::new("t").unwrap();
    let g = CString::new(guid()).unwrap();
    let uri = resource_uri();
    let bad_uri = CString::new("http://example.org/res").unwrap();
    // SAFETY: valid strings.
    unsafe {
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_MODEL_EXCHANGE,
                g.as_ptr(),
                uri.as_ptr(),
                &f,
                0,
                0
            )
            .is_null()
        );
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                g.as_ptr(),
                bad_uri.as_ptr(),
                &f,
                0,
                0
            )
            .is_null()
        );
        assert!(
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                std::ptr::null(),
                uri.as_ptr(),
                &f,
                0,
                0
            )
            .is_null()
        );
    }
    assert!(logged("Co-Simulation only"));
    assert!(logged("not a file:// URI"));
}

#[test]
fn state_machine_and_parameters() {
    let f = callbacks();
    let c = instantiate(&guid(), &f);
    assert!(!c.is_null());
    let mass = [vr("mass")];
    let accel = [vr("accel_demand")];
    let outs = [
        vr("vehicle_speed"),
        vr("fuel_rate"),
        vr("fuel_mass"),
        vr("distance"),
    ];
    let gear = [vr("gear")];
    let pedal_mode = [vr("pedal_mode")];
    let mut y = [0.0; 4];
    let mut g = [0i32];
    let mut b = [7i32];
    // SAFETY: live instance, arrays of the stated lengths.
    unsafe {
        // Before initialisation: doStep is an error; parameters can be set and read back.
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(fmi2SetReal(c, mass.as_ptr(), 1, [1700.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2GetReal(c, mass.as_ptr(), 1, y.as_mut_ptr()), FMI2_OK);
        assert_eq!(y[0], 1700.0);
        assert_eq!(
            fmi2GetBoolean(c, pedal_mode.as_ptr(), 1, b.as_mut_ptr()),
            FMI2_OK
        );
        assert_eq!(b[0], FMI2_FALSE);
        assert_eq!(
            fmi2SetReal(c, mass.as_ptr(), 1, [f64::NAN].as_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2SetReal(c, [9999u32].as_ptr(), 1, [1.0].as_ptr()),
            FMI2_ERROR
        );
        assert!(logged("value reference 9999"));
        assert_eq!(
            fmi2SetReal(c, [vr("brake_pedal")].as_ptr(), 1, [1.5].as_ptr()),
            FMI2_ERROR
        );
        assert!(logged("outside [0, 1]"));
        assert_eq!(
            fmi2SetupExperiment(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            FMI2_OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2SetReal(c, accel.as_ptr(), 1, [1.0].as_ptr()), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        // After initialisation: fixed parameters are rejected with a log line.
        assert_eq!(
            fmi2SetReal(c, mass.as_ptr(), 1, [1800.0].as_ptr()),
            FMI2_ERROR
        );
        assert!(logged("fixed parameter"));
        assert_eq!(
            fmi2SetBoolean(c, pedal_mode.as_ptr(), 1, [FMI2_TRUE].as_ptr()),
            FMI2_ERROR
        );
        assert_eq!(fmi2SetReal(c, outs.as_ptr(), 1, [1.0].as_ptr()), FMI2_ERROR);
        // Stepping: 2 s at 1 m/s² (100 steps of 10 ms, then one odd step).
        let mut t = 0.0;
        for _ in 0..200 {
            assert_eq!(fmi2DoStep(c, t, 0.01, FMI2_TRUE), FMI2_OK);
            t += 0.01;
        }
        assert_eq!(fmi2DoStep(c, t, 0.0037, FMI2_TRUE), FMI2_OK);
        t += 0.0037;
        assert_eq!(
            fmi2DoStep(c, t + 1.0, 0.01, FMI2_TRUE),
            FMI2_ERROR,
            "wrong communication point"
        );
        assert_eq!(fmi2DoStep(c, t, -0.01, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(fmi2GetReal(c, outs.as_ptr(), 4, y.as_mut_ptr()), FMI2_OK);
        assert!((y[0] - 2.0037).abs() < 0.01, "speed {}", y[0]);
        assert!(y[1] > 0.0 && y[2] > 0.0 && y[3] > 1.9);
        assert_eq!(fmi2GetInteger(c, gear.as_ptr(), 1, g.as_mut_ptr()), FMI2_OK);
        assert!(g[0] >= 1);
        let mut last = 0.0;
        assert_eq!(
            fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut last),
            FMI2_OK
        );
        assert!((last - t).abs() < 1e-12);
        // Unsupported optional functions report fmi2Error.
        let mut st: Fmi2FmuState = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut st), FMI2_ERROR);
        assert!(logged("canGetAndSetFMUstate = false"));
        assert_eq!(fmi2CancelStep(c), FMI2_ERROR);
        assert_eq!(
            fmi2SetRealInputDerivatives(c, accel.as_ptr(), 1, [1].as_ptr(), [0.0].as_ptr()),
            FMI2_ERROR
        );
        assert_eq!(
            fmi2GetDirectionalDerivative(
                c,
                outs.as_ptr(),
                1,
                accel.as_ptr(),
                1,
                [1.0].as_ptr(),
                y.as_mut_ptr()
            ),
            FMI2_ERROR
        );
        // Terminate, reset, and run again from the defaults.
        assert_eq!(fmi2Terminate(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, t, 0.01, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(fmi2GetReal(c, mass.as_ptr(), 1, y.as_mut_ptr()), FMI2_OK);
        assert_eq!(y[0], 1644.0);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, FMI2_TRUE), FMI2_OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn debug_logging_categories() {
    let f = callbacks();
    let c = instantiate(&guid(), &f);
    let cats = [c"logEvents".as_ptr()];
    let bad = [c"logEverything".as_ptr()];
    // SAFETY: live instance, valid arrays.
    unsafe {
        assert_eq!(fmi2SetDebugLogging(c, FMI2_TRUE, 1, cats.as_ptr()), FMI2_OK);
        assert_eq!(
            fmi2SetDebugLogging(c, FMI2_TRUE, 1, bad.as_ptr()),
            FMI2_ERROR
        );
        assert_eq!(fmi2SetDebugLogging(c, FMI2_TRUE, 1, cats.as_ptr()), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(
            fmi2SetReal(c, [vr("accel_demand")].as_ptr(), 1, [2.0].as_ptr()),
            FMI2_OK
        );
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let mut t = 0.0;
        for _ in 0..500 {
            assert_eq!(fmi2DoStep(c, t, 0.01, FMI2_TRUE), FMI2_OK);
            t += 0.01;
        }
        fmi2FreeInstance(c);
    }
    let log = LOG.lock().unwrap();
    assert!(
        log.iter()
            .any(|(s, cat, m)| *s == FMI2_OK && cat == "logEvents" && m.contains("gear 1 -> 2"))
    );
    assert!(
        !log.iter().any(|(_, cat, _)| cat == "logCalls"),
        "logCalls not enabled"
    );
}

#[test]
fn version_and_platform() {
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetVersion()) }
            .to_str()
            .unwrap(),
        "2.0"
    );
    assert_eq!(
        unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) }
            .to_str()
            .unwrap(),
        "default"
    );
}
