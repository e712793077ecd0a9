//! The exported FMI 3.0 C functions: every function of fmi3FunctionTypes.h, so that importers that
//! resolve all symbols load the library. Co-Simulation is implemented; what the FMU does not
//! provide (Model Exchange, Scheduled Execution, FMU state, derivatives, clocks, configuration
//! mode, variable types it has none of) answers fmi3Error with a log line naming the reason.
//! Every function checks its pointers and catches panics (nothing unwinds into the caller).

use crate::instance::{Category, Instance, Logger, State};
use crate::types::*;
use std::ffi::{CStr, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Runs `f`, turning a panic into fmi3Fatal.
fn guard(f: impl FnOnce() -> Fmi3Status) -> Fmi3Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(FMI3_FATAL)
}

/// The instance behind `c`, or `None` for a null pointer.
///
/// # Safety
/// `c` must be null or a pointer returned by [`fmi3InstantiateCoSimulation`] and not yet freed.
unsafe fn instance<'a>(c: Fmi3Instance) -> Option<&'a mut Instance> {
    // SAFETY: per the contract above.
    unsafe { (c as *mut Instance).as_mut() }
}

/// Runs `f` on the instance `c` with panic protection; null → fmi3Error; panic → fmi3Fatal and the
/// instance goes to the error state.
fn with_instance(
    c: Fmi3Instance,
    fname: &str,
    f: impl FnOnce(&mut Instance) -> Fmi3Status,
) -> Fmi3Status {
    // SAFETY: the FMI contract: `c` is null or a live instance of this FMU.
    let Some(inst) = (unsafe { instance(c) }) else {
        return FMI3_ERROR;
    };
    let ptr: *mut Instance = inst;
    let status = guard(|| {
        inst.call(fname);
        f(inst)
    });
    if status == FMI3_FATAL {
        // SAFETY: `ptr` is the live instance; the closure that borrowed it has ended.
        let inst = unsafe { &mut *ptr };
        inst.state = State::Error;
        inst.log(
            FMI3_FATAL,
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
unsafe fn string(s: Fmi3String) -> Option<String> {
    if s.is_null() {
        return None;
    }
    // SAFETY: per the contract above.
    Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

/// Writes `x` through `p` if `p` is not null.
///
/// # Safety
/// `p` must be null or point to a writable `T`.
unsafe fn put<T>(p: *mut T, x: T) -> bool {
    // SAFETY: per the contract above.
    match unsafe { p.as_mut() } {
        Some(r) => {
            *r = x;
            true
        }
        None => false,
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n_categories: usize,
    categories: *const Fmi3String,
) -> Fmi3Status {
    with_instance(c, "fmi3SetDebugLogging", |inst| {
        // SAFETY: FMI contract: `categories` holds `n_categories` strings.
        let Some(cats) = (unsafe { slice(categories, n_categories) }) else {
            return inst.error("fmi3SetDebugLogging: categories is null");
        };
        let mut names = Vec::with_capacity(cats.len());
        for &s in cats {
            // SAFETY: FMI contract.
            match unsafe { string(s) } {
                Some(n) => names.push(n),
                None => return inst.error("fmi3SetDebugLogging: a category is null"),
            }
        }
        inst.set_debug_logging(logging_on, &names)
    })
}

/// Logs a failed instantiation and returns null.
fn refuse(logger: &Logger, name: &str, fname: &str, msg: &str) -> Fmi3Instance {
    logger.send(
        FMI3_ERROR,
        "logStatusError",
        &format!("{name}: {fname}: {msg}"),
    );
    std::ptr::null_mut()
}

/// # Safety
/// FMI 3.0 contract: strings NUL-terminated or null; `required_intermediate_variables` holds
/// `n_required` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    // Allowed either way: the FMU never returns early (mightReturnEarlyFromDoStep = false).
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _intermediate_update: Fmi3IntermediateUpdateCallback,
) -> Fmi3Instance {
    const F: &str = "fmi3InstantiateCoSimulation";
    let logger = Logger {
        environment: instance_environment,
        callback: log_message,
    };
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract.
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        if name.is_empty() {
            return refuse(&logger, &name, F, "instanceName must be a non-empty string");
        }
        if n_required_intermediate_variables != 0 {
            return refuse(
                &logger,
                &name,
                F,
                "requiredIntermediateVariables must be empty (providesIntermediateUpdate = false)",
            );
        }
        // SAFETY: FMI contract.
        let Some(token) = (unsafe { string(instantiation_token) }) else {
            return refuse(&logger, &name, F, "instantiationToken is null");
        };
        // SAFETY: FMI contract.
        let Some(path) = (unsafe { string(resource_path) }) else {
            return refuse(
                &logger,
                &name,
                F,
                "resourcePath is null (the vehicle tables are read from resources/)",
            );
        };
        match Instance::new(
            name.clone(),
            &token,
            std::path::Path::new(&path),
            logger,
            logging_on,
            event_mode_used,
        ) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as Fmi3Instance,
            Err(e) => refuse(&logger, &name, F, &e),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    let logger = Logger {
        environment: instance_environment,
        callback: log_message,
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract.
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        refuse(
            &logger,
            &name,
            "fmi3InstantiateModelExchange",
            "Model Exchange is not supported (this FMU implements Co-Simulation only)",
        )
    }));
    std::ptr::null_mut()
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _clock_update: Fmi3ClockUpdateCallback,
    _lock_preemption: Fmi3PreemptionCallback,
    _unlock_preemption: Fmi3PreemptionCallback,
) -> Fmi3Instance {
    let logger = Logger {
        environment: instance_environment,
        callback: log_message,
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract.
        let name = unsafe { string(instance_name) }.unwrap_or_default();
        refuse(
            &logger,
            &name,
            "fmi3InstantiateScheduledExecution",
            "Scheduled Execution is not supported (this FMU implements Co-Simulation only)",
        )
    }));
    std::ptr::null_mut()
}

/// # Safety
/// `c` null or a live instance; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from Box::into_raw in fmi3InstantiateCoSimulation and is freed once.
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    }));
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: Fmi3Float64,
    start_time: Fmi3Float64,
    _stop_time_defined: Fmi3Boolean,
    _stop_time: Fmi3Float64,
) -> Fmi3Status {
    with_instance(c, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization_mode(start_time)
    })
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Fmi3Instance) -> Fmi3Status {
    with_instance(c, "fmi3ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(c: Fmi3Instance) -> Fmi3Status {
    with_instance(c, "fmi3EnterEventMode", |i| i.enter_event_mode())
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(c: Fmi3Instance) -> Fmi3Status {
    with_instance(c, "fmi3EnterStepMode", |i| i.enter_step_mode())
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: Fmi3Instance) -> Fmi3Status {
    with_instance(c, "fmi3Terminate", |i| i.terminate())
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: Fmi3Instance) -> Fmi3Status {
    with_instance(c, "fmi3Reset", |i| i.reset())
}

/// Checks `nValues == nValueReferences` (every variable of this FMU is a scalar).
fn scalar_count(
    inst: &Instance,
    fname: &str,
    nvr: usize,
    nvalues: usize,
) -> Result<(), Fmi3Status> {
    if nvr == nvalues {
        Ok(())
    } else {
        Err(inst.error(&format!(
            "{fname}: nValues = {nvalues} differs from nValueReferences = {nvr} (every variable is a scalar)"
        )))
    }
}

macro_rules! getter {
    ($fname:ident, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract: `vr` holds `nvr` and `value` `nvalues` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            value: *mut $t,
            nvalues: usize,
        ) -> Fmi3Status {
            with_instance(c, stringify!($fname), |inst| {
                if let Err(s) = scalar_count(inst, stringify!($fname), nvr, nvalues) {
                    return s;
                }
                // SAFETY: FMI contract.
                let (Some(vrs), Some(vals)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
                else {
                    return inst.error(concat!(
                        stringify!($fname),
                        ": valueReferences or values is null"
                    ));
                };
                inst.$method(vrs, vals)
            })
        }
    };
}

macro_rules! setter {
    ($fname:ident, $t:ty, $method:ident) => {
        /// # Safety
        /// FMI 3.0 contract: `vr` holds `nvr` and `value` `nvalues` elements.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $fname(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            value: *const $t,
            nvalues: usize,
        ) -> Fmi3Status {
            with_instance(c, stringify!($fname), |inst| {
                if let Err(s) = scalar_count(inst, stringify!($fname), nvr, nvalues) {
                    return s;
                }
                // SAFETY: FMI contract.
                let (Some(vrs), Some(vals)) =
                    (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
                else {
                    return inst.error(concat!(
                        stringify!($fname),
                        ": valueReferences or values is null"
                    ));
                };
                inst.$method(vrs, vals)
            })
        }
    };
}

getter!(fmi3GetFloat64, Fmi3Float64, get_float64);
getter!(fmi3GetInt32, Fmi3Int32, get_int32);
getter!(fmi3GetBoolean, Fmi3Boolean, get_boolean);
setter!(fmi3SetFloat64, Fmi3Float64, set_float64);
setter!(fmi3SetInt32, Fmi3Int32, set_int32);
setter!(fmi3SetBoolean, Fmi3Boolean, set_boolean);

/// Access to a type the FMU has no variable of: an empty request is fine, any value reference is
/// an error naming it.
fn no_variable_of_type(
    c: Fmi3Instance,
    fname: &str,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    ty: &str,
) -> Fmi3Status {
    with_instance(c, fname, |inst| {
        // SAFETY: FMI contract: `vr` holds `nvr` elements.
        match unsafe { slice(vr, nvr) } {
            Some([]) => FMI3_OK,
            Some(v) => inst.error(&format!(
                "{fname}: no {ty} variable has value reference {} (this FMU has Float64, Int32 and Boolean variables only)",
                v[0]
            )),
            None => inst.error(&format!("{fname}: valueReferences is null")),
        }
    })
}

macro_rules! absent_type {
    ($get:ident, $set:ident, $t:ty, $tyname:literal) => {
        /// # Safety
        /// FMI 3.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            _value: *mut $t,
            _nvalues: usize,
        ) -> Fmi3Status {
            no_variable_of_type(c, stringify!($get), vr, nvr, $tyname)
        }

        /// # Safety
        /// FMI 3.0 contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            _value: *const $t,
            _nvalues: usize,
        ) -> Fmi3Status {
            no_variable_of_type(c, stringify!($set), vr, nvr, $tyname)
        }
    };
}

absent_type!(fmi3GetFloat32, fmi3SetFloat32, Fmi3Float32, "Float32");
absent_type!(fmi3GetInt8, fmi3SetInt8, Fmi3Int8, "Int8");
absent_type!(fmi3GetUInt8, fmi3SetUInt8, Fmi3UInt8, "UInt8");
absent_type!(fmi3GetInt16, fmi3SetInt16, Fmi3Int16, "Int16");
absent_type!(fmi3GetUInt16, fmi3SetUInt16, Fmi3UInt16, "UInt16");
absent_type!(fmi3GetUInt32, fmi3SetUInt32, Fmi3UInt32, "UInt32");
absent_type!(fmi3GetInt64, fmi3SetInt64, Fmi3Int64, "Int64");
absent_type!(fmi3GetUInt64, fmi3SetUInt64, Fmi3UInt64, "UInt64");
absent_type!(fmi3GetString, fmi3SetString, Fmi3String, "String");

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _value_sizes: *mut usize,
    _values: *mut Fmi3Binary,
    _nvalues: usize,
) -> Fmi3Status {
    no_variable_of_type(c, "fmi3GetBinary", vr, nvr, "Binary")
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _value_sizes: *const usize,
    _values: *const Fmi3Binary,
    _nvalues: usize,
) -> Fmi3Status {
    no_variable_of_type(c, "fmi3SetBinary", vr, nvr, "Binary")
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _values: *mut Fmi3Clock,
) -> Fmi3Status {
    no_variable_of_type(c, "fmi3GetClock", vr, nvr, "Clock")
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    _values: *const Fmi3Clock,
) -> Fmi3Status {
    no_variable_of_type(c, "fmi3SetClock", vr, nvr, "Clock")
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    current_communication_point: Fmi3Float64,
    communication_step_size: Fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut Fmi3Float64,
) -> Fmi3Status {
    with_instance(c, "fmi3DoStep", |inst| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return inst.error(
                "fmi3DoStep: eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not be null",
            );
        }
        let r = inst.do_step(current_communication_point, communication_step_size);
        // SAFETY: checked non-null; FMI contract: each points to one value.
        unsafe {
            put(event_handling_needed, false);
            put(terminate_simulation, false);
            put(early_return, false);
            put(last_successful_time, r.last_successful_time_s);
        }
        r.status
    })
}

/// # Safety
/// FMI 3.0 contract.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: Fmi3Instance,
    discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    nominals_of_continuous_states_changed: *mut Fmi3Boolean,
    values_of_continuous_states_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean,
    next_event_time: *mut Fmi3Float64,
) -> Fmi3Status {
    with_instance(c, "fmi3UpdateDiscreteStates", |inst| {
        let flags = [
            discrete_states_need_update,
            terminate_simulation,
            nominals_of_continuous_states_changed,
            values_of_continuous_states_changed,
            next_event_time_defined,
        ];
        if flags.iter().any(|p| p.is_null()) || next_event_time.is_null() {
            return inst.error("fmi3UpdateDiscreteStates: an out-argument is null");
        }
        let s = inst.update_discrete_states();
        if s == FMI3_OK {
            for p in flags {
                // SAFETY: checked non-null; FMI contract.
                unsafe { put(p, false) };
            }
            // SAFETY: checked non-null; FMI contract.
            unsafe { put(next_event_time, 0.0) };
        }
        s
    })
}

/// Logs that `fname` is not supported and why; fmi3Error.
fn unsupported(c: Fmi3Instance, fname: &str, why: &str) -> Fmi3Status {
    with_instance(c, fname, |inst| {
        inst.error(&format!("{fname} is not supported: {why}"))
    })
}

/// Defines exported functions that only answer [`unsupported`].
macro_rules! unsupported_fns {
    ($($fname:ident ( $($arg:ident : $t:ty),* ) => $why:expr;)*) => {
        $(
            /// Not supported: answers fmi3Error with a log line.
            ///
            /// # Safety
            /// FMI 3.0 contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $fname(c: Fmi3Instance $(, $arg: $t)*) -> Fmi3Status {
                $(let _ = $arg;)*
                unsupported(c, stringify!($fname), $why)
            }
        )*
    };
}

const NO_STATE: &str = "canGetAndSetFMUState = false";
const NO_SERIALIZE: &str = "canSerializeFMUState = false";
const NO_ME: &str = "Model Exchange is not supported (Co-Simulation only)";
const NO_CLOCKS: &str =
    "the FMU has no clocks (Scheduled Execution and clocked Co-Simulation are not supported)";

unsupported_fns! {
    fmi3GetNumberOfVariableDependencies(vr: Fmi3ValueReference, n: *mut usize)
        => "no dependency information (every output may depend on every input)";
    fmi3GetVariableDependencies(dependent: Fmi3ValueReference, element_of_dependent: *mut usize,
        independents: *mut Fmi3ValueReference, element_of_independents: *mut usize,
        kinds: *mut Fmi3DependencyKind, n: usize)
        => "no dependency information (every output may depend on every input)";
    fmi3GetFMUState(state: *mut Fmi3FmuState) => NO_STATE;
    fmi3SetFMUState(state: Fmi3FmuState) => NO_STATE;
    fmi3FreeFMUState(state: *mut Fmi3FmuState) => NO_STATE;
    fmi3SerializedFMUStateSize(state: Fmi3FmuState, size: *mut usize) => NO_SERIALIZE;
    fmi3SerializeFMUState(state: Fmi3FmuState, bytes: *mut Fmi3Byte, size: usize) => NO_SERIALIZE;
    fmi3DeserializeFMUState(bytes: *const Fmi3Byte, size: usize, state: *mut Fmi3FmuState)
        => NO_SERIALIZE;
    fmi3GetDirectionalDerivative(unknowns: *const Fmi3ValueReference, n_unknowns: usize,
        knowns: *const Fmi3ValueReference, n_knowns: usize, seed: *const Fmi3Float64, n_seed: usize,
        sensitivity: *mut Fmi3Float64, n_sensitivity: usize)
        => "providesDirectionalDerivatives = false";
    fmi3GetAdjointDerivative(unknowns: *const Fmi3ValueReference, n_unknowns: usize,
        knowns: *const Fmi3ValueReference, n_knowns: usize, seed: *const Fmi3Float64, n_seed: usize,
        sensitivity: *mut Fmi3Float64, n_sensitivity: usize)
        => "providesAdjointDerivatives = false";
    fmi3EnterConfigurationMode() => "the FMU has no structural parameters";
    fmi3ExitConfigurationMode() => "the FMU has no structural parameters";
    fmi3GetIntervalDecimal(vr: *const Fmi3ValueReference, nvr: usize, intervals: *mut Fmi3Float64,
        qualifiers: *mut Fmi3IntervalQualifier) => NO_CLOCKS;
    fmi3GetIntervalFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *mut Fmi3UInt64,
        resolutions: *mut Fmi3UInt64, qualifiers: *mut Fmi3IntervalQualifier) => NO_CLOCKS;
    fmi3GetShiftDecimal(vr: *const Fmi3ValueReference, nvr: usize, shifts: *mut Fmi3Float64)
        => NO_CLOCKS;
    fmi3GetShiftFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *mut Fmi3UInt64,
        resolutions: *mut Fmi3UInt64) => NO_CLOCKS;
    fmi3SetIntervalDecimal(vr: *const Fmi3ValueReference, nvr: usize, intervals: *const Fmi3Float64)
        => NO_CLOCKS;
    fmi3SetIntervalFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *const Fmi3UInt64,
        resolutions: *const Fmi3UInt64) => NO_CLOCKS;
    fmi3SetShiftDecimal(vr: *const Fmi3ValueReference, nvr: usize, shifts: *const Fmi3Float64)
        => NO_CLOCKS;
    fmi3SetShiftFraction(vr: *const Fmi3ValueReference, nvr: usize, counters: *const Fmi3UInt64,
        resolutions: *const Fmi3UInt64) => NO_CLOCKS;
    fmi3EvaluateDiscreteStates() => "providesEvaluateDiscreteStates = false";
    fmi3EnterContinuousTimeMode() => NO_ME;
    fmi3CompletedIntegratorStep(no_set_prior: Fmi3Boolean, enter_event_mode: *mut Fmi3Boolean,
        terminate_simulation: *mut Fmi3Boolean) => NO_ME;
    fmi3SetTime(time: Fmi3Float64) => NO_ME;
    fmi3SetContinuousStates(states: *const Fmi3Float64, n: usize) => NO_ME;
    fmi3GetContinuousStateDerivatives(derivatives: *mut Fmi3Float64, n: usize) => NO_ME;
    fmi3GetEventIndicators(indicators: *mut Fmi3Float64, n: usize) => NO_ME;
    fmi3GetContinuousStates(states: *mut Fmi3Float64, n: usize) => NO_ME;
    fmi3GetNominalsOfContinuousStates(nominals: *mut Fmi3Float64, n: usize) => NO_ME;
    fmi3GetNumberOfEventIndicators(n: *mut usize) => NO_ME;
    fmi3GetNumberOfContinuousStates(n: *mut usize) => NO_ME;
    fmi3GetOutputDerivatives(vr: *const Fmi3ValueReference, nvr: usize, orders: *const Fmi3Int32,
        values: *mut Fmi3Float64, n_values: usize) => "maxOutputDerivativeOrder = 0";
    fmi3ActivateModelPartition(clock: Fmi3ValueReference, activation_time: Fmi3Float64)
        => NO_CLOCKS;
}

#[allow(dead_code)]
const _: () = {
    let _ = FMI3_WARNING;
    let _ = FMI3_DISCARD;
};
