//! The FMI functions an FMU's binary must export, checked at load (before either backend
//! calls into the library): the same set FMPy 0.3.32 resolves when it loads an FMU (its
//! `_FMU._loadFunctions` looks up every `fmi2*`/`fmi3*` method of `FMU2Slave`, `FMU2Model`,
//! `FMU3Slave` and `FMU3Model`, so a binary lacking one is refused by FMPy), so the native
//! backend accepts exactly the binaries the fmpy backend accepts, and no FMI call made later
//! can find a missing function.

use std::path::Path;

use super::archive::{FmuArchive, InterfaceType, RunnableInterface};
use super::description::FmiVersion;
use super::error::{FmuError, RuntimeError};

/// FMI 2.0 functions common to Co-Simulation and Model Exchange (FMPy's `_FMU2`).
const FMI2_COMMON: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
];

/// FMI 2.0 Co-Simulation functions (FMPy's `FMU2Slave`).
const FMI2_CS: &[&str] = &[
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// FMI 2.0 Model Exchange functions (FMPy's `FMU2Model`).
const FMI2_ME: &[&str] = &[
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

/// FMI 3.0 functions: FMPy's `_FMU3` declares all of them for every interface (its
/// `FMU3Slave` and `FMU3Model` resolve the same 75).
const FMI3_ALL: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

/// The functions a binary must export to be run through `iface` (FMPy 0.3.32's set).
pub fn required_functions(version: FmiVersion, kind: InterfaceType) -> Vec<&'static str> {
    match (version, kind) {
        (FmiVersion::V2, InterfaceType::CoSimulation) => [FMI2_COMMON, FMI2_CS].concat(),
        (FmiVersion::V2, InterfaceType::ModelExchange) => [FMI2_COMMON, FMI2_ME].concat(),
        (FmiVersion::V3, _) => FMI3_ALL.to_vec(),
    }
}

/// The binary's path inside an extraction folder of `archive`.
pub fn binary_entry(iface: &RunnableInterface) -> String {
    format!(
        "binaries/{}/{}{}",
        FmuArchive::host_platform(iface.fmi_version),
        iface.model_identifier,
        std::env::consts::DLL_SUFFIX
    )
}

/// Opens the binary of `archive` (extracted in `dir`) and refuses it when it lacks a function
/// of [`required_functions`]: the first missing one is named, with the interface that needs it.
pub fn check_binary(
    archive: &FmuArchive,
    iface: &RunnableInterface,
    dir: &Path,
) -> Result<(), FmuError> {
    let entry = binary_entry(iface);
    let binary = dir.join(&entry);
    // SAFETY: loading a shared library runs its initialisers; both backends load this same
    // binary right after this check, so the check adds no code that would not run anyway.
    let lib = unsafe { libloading::Library::new(&binary) }.map_err(|e| {
        FmuError::Runtime(RuntimeError::Load {
            path: archive.path.clone(),
            message: format!("cannot open the binary {entry}: {e}"),
        })
    })?;
    for name in required_functions(iface.fmi_version, iface.kind) {
        // SAFETY: the symbol is only looked up, never called or dereferenced here.
        let found = unsafe { lib.get::<*const ()>(name.as_bytes()) }.is_ok();
        if !found {
            return Err(FmuError::Runtime(RuntimeError::MissingFunction {
                path: archive.path.clone(),
                binary: entry,
                function: name,
                interface: format!(
                    "FMI {} {}",
                    match iface.fmi_version {
                        FmiVersion::V2 => "2.0",
                        FmiVersion::V3 => "3.0",
                    },
                    iface.kind.as_str()
                ),
            }));
        }
    }
    Ok(())
}
