//! C types of the FMI 3.0 API (fmi3PlatformTypes.h, fmi3FunctionTypes.h).

use std::ffi::{c_char, c_int, c_void};

pub type Fmi3Instance = *mut c_void;
pub type Fmi3InstanceEnvironment = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
pub type Fmi3Float32 = f32;
pub type Fmi3Float64 = f64;
pub type Fmi3Int8 = i8;
pub type Fmi3UInt8 = u8;
pub type Fmi3Int16 = i16;
pub type Fmi3UInt16 = u16;
pub type Fmi3Int32 = i32;
pub type Fmi3UInt32 = u32;
pub type Fmi3Int64 = i64;
pub type Fmi3UInt64 = u64;
/// C99 `bool` (one byte, 0 or 1).
pub type Fmi3Boolean = bool;
pub type Fmi3Char = c_char;
pub type Fmi3String = *const c_char;
pub type Fmi3Byte = u8;
pub type Fmi3Binary = *const u8;
pub type Fmi3Clock = bool;

/// fmi3Status as an integer (a C enum; not a Rust enum, a caller may pass any value).
pub type Fmi3Status = c_int;
pub const FMI3_OK: Fmi3Status = 0;
pub const FMI3_WARNING: Fmi3Status = 1;
pub const FMI3_DISCARD: Fmi3Status = 2;
pub const FMI3_ERROR: Fmi3Status = 3;
pub const FMI3_FATAL: Fmi3Status = 4;

/// fmi3DependencyKind (a C enum).
pub type Fmi3DependencyKind = c_int;
/// fmi3IntervalQualifier (a C enum).
pub type Fmi3IntervalQualifier = c_int;

/// fmi3LogMessageCallback (not variadic in FMI 3.0: the message is already formatted).
pub type Fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(Fmi3InstanceEnvironment, Fmi3Status, Fmi3String, Fmi3String)>;

/// fmi3IntermediateUpdateCallback (never called: providesIntermediateUpdate = false).
pub type Fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        Fmi3InstanceEnvironment,
        Fmi3Float64,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut Fmi3Float64,
    ),
>;

/// fmi3ClockUpdateCallback (Scheduled Execution, not supported).
pub type Fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(Fmi3InstanceEnvironment)>;
/// fmi3LockPreemptionCallback / fmi3UnlockPreemptionCallback (Scheduled Execution).
pub type Fmi3PreemptionCallback = Option<unsafe extern "C" fn()>;
