//! The exported FMI 2.0 Co-Simulation C functions. Every function checks its pointers, catches
//! panics (nothing unwinds into the caller) and logs through the instance's logger.

use super::instance::{Category, Instance, State, log_raw};
use super::resource_uri::resource_dir;
use super::types::*;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Runs `f`, turning a panic into fmi2Fatal.
fn guard(f: impl FnOnce() -> Fmi2Status) -> Fmi2Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(FMI2_FATAL)
}

/// The instance behind `c`, or `None` for a null pointer.
///
/// # Safety
/// `c` must be null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn instance<'a>(c: Fmi2Component) -> Option<&'a mut Instance> {
    // SAFETY: per the contract above.
    unsafe { (c as *mut Instance).as_mut() }
}

/// Runs `f` on the instance `c` with panic protection; null → fmi2Error; panic → fmi2Fatal and the
/// instance goes to the error state.
fn with_instance(
    c: Fmi2Component,
    fname: &str,
    f: impl FnOnce(&mut Instance) -> Fmi2Status,
) -> Fmi2Status {
    // SAFETY: the FMI contract: `c` is null or a live instance of this FMU.
    let Some(inst) = (unsafe { instance(c) }) else {
        return FMI2_ERROR;
    };
    inst.call(fname);
    let ptr: *mut Instance = inst;
    let status = guard(|| f(inst));
    if status == FMI2_FATAL {
        // SAFETY: `ptr` is the live instance; the closure that borrowed it has ended.
        let inst = unsafe { &mut *ptr };
        inst.state = State::Error;
        inst.log(
            FMI2_FATAL,
            Category::Error,
            &format!("{fname}: internal error (panic caught)"),
        );
    }
    status
}

/// A slice from a C array; `None` if the pointer is null while `n > 0`.
///
/// # Safety
/// `p` must point to `n` valid elements when non-null.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: per the contract above.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// `p` must point to `n` writable elements when non-null.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() {
        return None;
    }
    // SAFETY: per the contract above.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// # Safety
/// `s` must be null or a NUL-terminated string.
unsafe fn string(s: Fmi2String) -> Option<String> {
    if s.is_null() {
        return None;
    }
    // SAFETY: per the contract above.
    Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0 contract: strings NUL-terminated or null, `functions` null or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    fmu_guid: Fmi2String,
    fmu_resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract.
        let callbacks = match unsafe { functions.as_ref() } {
            Some(f) => *f,
            None => return std::ptr::null_mut(),
        };
        // SAFETY: FMI contract.
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        let cname = CString::new(name.clone()).unwrap_or_default();
        let fail = |msg: String| {
            log_raw(
                &callbacks,
                &cname,
                FMI2_ERROR,
                "logStatusError",
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return fail(format!(
                "fmuType {fmu_type} is not supported (this FMU implements Co-Simulation only, fmi2CoSimulation = {FMI2_CO_SIMULATION})"
            ));
        }
        // SAFETY: FMI contract.
        let Some(guid) = (unsafe { string(fmu_guid) }) else {
            return fail("fmuGUID is null".into());
        };
        // SAFETY: FMI contract.
        let Some(uri) = (unsafe { string(fmu_resource_location) }) else {
            return fail(
                "fmuResourceLocation is null (the vehicle tables are read from resources/)".into(),
            );
        };
        let dir = match resource_dir(&uri) {
            Ok(d) => d,
            Err(e) => return fail(e.to_string()),
        };
        match Instance::new(
            cname.clone(),
            &guid,
            &dir,
            callbacks,
            logging_on != FMI2_FALSE,
        ) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as Fmi2Component,
            Err(e) => fail(e),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` null or a live instance; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from Box::into_raw in fmi2Instantiate and is freed once.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }));
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", |inst| {
        // SAFETY: FMI contract: `categories` holds `n_categories` strings.
        let Some(cats) = (unsafe { slice(categories, n_categories) }) else {
            return inst.error("fmi2SetDebugLogging: categories is null");
        };
        let mut names = Vec::with_capacity(cats.len());
        for &s in cats {
            // SAFETY: FMI contract.
            match unsafe { string(s) } {
                Some(n) => names.push(n),
                None => return inst.error("fmi2SetDebugLogging: a category is null"),
            }
        }
        inst.set_debug_logging(logging_on != FMI2_FALSE, &names)
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: Fmi2Real,
    start_time: Fmi2Real,
    _stop_time_defined: Fmi2Boolean,
    _stop_time: Fmi2Real,
) -> Fmi2Status {
    with_instance(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(start_time)
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2Terminate", |i| i.terminate())
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with_instance(c, "fmi2Reset", |i| i.reset())
}

macro_rules! getter {
    ($fname:ident, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> Fmi2Status {
            with_instance(c, stringify!($fname), |inst| {
                // SAFETY: FMI contract.
                let (Some(vrs), Some(vals)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
                else {
                    return inst.error(concat!(stringify!($fname), ": vr or value is null"));
                };
                inst.$method(vrs, vals)
            })
        }
    };
}

macro_rules! setter {
    ($fname:ident, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Fmi2Component,
            vr: *const Fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> Fmi2Status {
            with_instance(c, stringify!($fname), |inst| {
                // SAFETY: FMI contract.
                let (Some(vrs), Some(vals)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
                else {
                    return inst.error(concat!(stringify!($fname), ": vr or value is null"));
                };
                inst.$method(vrs, vals)
            })
        }
    };
}

getter!(fmi2GetReal, Fmi2Real, get_real);
getter!(fmi2GetInteger, Fmi2Integer, get_integer);
getter!(fmi2GetBoolean, Fmi2Boolean, get_boolean);
setter!(fmi2SetReal, Fmi2Real, set_real);
setter!(fmi2SetInteger, Fmi2Integer, set_integer);
setter!(fmi2SetBoolean, Fmi2Boolean, set_boolean);

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2GetString", |inst| {
        // SAFETY: FMI contract.
        match unsafe { slice(vr, nvr) } {
            Some([]) => FMI2_OK,
            Some(v) => inst.error(&format!(
                "fmi2GetString: no String variable has value reference {}",
                v[0]
            )),
            None => inst.error("fmi2GetString: vr is null"),
        }
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    _value: *const Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2SetString", |inst| {
        // SAFETY: FMI contract.
        match unsafe { slice(vr, nvr) } {
            Some([]) => FMI2_OK,
            Some(v) => inst.error(&format!(
                "fmi2SetString: no String variable has value reference {}",
                v[0]
            )),
            None => inst.error("fmi2SetString: vr is null"),
        }
    })
}

fn unsupported(c: Fmi2Component, fname: &str, why: &str) -> Fmi2Status {
    with_instance(c, fname, |inst| {
        inst.error(&format!("{fname} is not supported: {why}"))
    })
}

const NO_STATE: &str = "canGetAndSetFMUstate = false";

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: Fmi2Component,
    _state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsupported(c, "fmi2GetFMUstate", NO_STATE)
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, _state: Fmi2FmuState) -> Fmi2Status {
    unsupported(c, "fmi2SetFMUstate", NO_STATE)
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    _state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsupported(c, "fmi2FreeFMUstate", NO_STATE)
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    _state: Fmi2FmuState,
    _size: *mut usize,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2SerializedFMUstateSize",
        "canSerializeFMUstate = false",
    )
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    _state: Fmi2FmuState,
    _bytes: *mut Fmi2Byte,
    _size: usize,
) -> Fmi2Status {
    unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate = false")
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    _bytes: *const Fmi2Byte,
    _size: usize,
    _state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate = false")
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const Fmi2Real,
    _dv_unknown: *mut Fmi2Real,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "providesDirectionalDerivative = false",
    )
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *const Fmi2Real,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2SetRealInputDerivatives",
        "canInterpolateInputs = false",
    )
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _nvr: usize,
    _order: *const Fmi2Integer,
    _value: *mut Fmi2Real,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2GetRealOutputDerivatives",
        "maxOutputDerivativeOrder = 0",
    )
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: Fmi2Real,
    communication_step_size: Fmi2Real,
    _no_set_fmu_state_prior: Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2DoStep", |inst| {
        inst.do_step(current_communication_point, communication_step_size)
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    unsupported(
        c,
        "fmi2CancelStep",
        "canRunAsynchronuously = false (fmi2DoStep never returns fmi2Pending)",
    )
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: Fmi2StatusKind,
    _value: *mut Fmi2Status,
) -> Fmi2Status {
    with_instance(c, "fmi2GetStatus", |inst| {
        inst.log(
            FMI2_DISCARD,
            Category::Warning,
            "fmi2GetStatus: no asynchronous step status (fmi2DoStep never returns fmi2Pending)",
        );
        FMI2_DISCARD
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Real,
) -> Fmi2Status {
    with_instance(c, "fmi2GetRealStatus", |inst| {
        if value.is_null() {
            return inst.error("fmi2GetRealStatus: value is null");
        }
        if kind == FMI2_LAST_SUCCESSFUL_TIME {
            // SAFETY: checked non-null; FMI contract: points to one fmi2Real.
            unsafe { *value = inst.time_s() };
            FMI2_OK
        } else {
            inst.log(FMI2_DISCARD, Category::Warning, &format!("fmi2GetRealStatus: status kind {kind} not available (only fmi2LastSuccessfulTime)"));
            FMI2_DISCARD
        }
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    _value: *mut Fmi2Integer,
) -> Fmi2Status {
    with_instance(c, "fmi2GetIntegerStatus", |inst| {
        inst.log(
            FMI2_DISCARD,
            Category::Warning,
            &format!("fmi2GetIntegerStatus: status kind {kind} not available"),
        );
        FMI2_DISCARD
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_instance(c, "fmi2GetBooleanStatus", |inst| {
        if value.is_null() {
            return inst.error("fmi2GetBooleanStatus: value is null");
        }
        if kind == FMI2_TERMINATED {
            // SAFETY: checked non-null; FMI contract.
            unsafe { *value = FMI2_FALSE };
            FMI2_OK
        } else {
            inst.log(
                FMI2_DISCARD,
                Category::Warning,
                &format!(
                    "fmi2GetBooleanStatus: status kind {kind} not available (only fmi2Terminated)"
                ),
            );
            FMI2_DISCARD
        }
    })
}

/// # Safety
/// FMI 2.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    with_instance(c, "fmi2GetStringStatus", |inst| {
        inst.log(FMI2_DISCARD, Category::Warning, &format!("fmi2GetStringStatus: status kind {kind} not available (fmi2PendingStatus is never set)"));
        FMI2_DISCARD
    })
}

#[allow(dead_code)]
const _: () = {
    let _ = FMI2_MODEL_EXCHANGE;
    let _ = FMI2_WARNING;
    let _ = FMI2_DO_STEP_STATUS;
    let _ = FMI2_PENDING_STATUS;
    let _ = FMI2_TRUE;
};
