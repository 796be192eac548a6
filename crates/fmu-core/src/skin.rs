//! What the `extern "C"` skins of every FMI version share at the C boundary: the panic guard
//! around each function, the conversion of handles, arrays and strings, and the status codes
//! (the same numbers in FMI 2.0 and 3.0).
//!
//! # Safety
//! The unsafe functions here take the raw arguments of an FMI function; their contract is the
//! skins' (see `fmi2::ffi`): arrays have the stated length or are NULL, strings are
//! NUL-terminated, a component is NULL or one this library made and has not freed.
#![allow(clippy::missing_safety_doc)]

use crate::fmu_state::Snapshot;
use crate::handle::{free_handle, from_handle, into_handle};
use crate::instance::{Instance, Interface, Outcome, State, Version};
use crate::logger::Logger;
use crate::model::{Model, ModelInfo};
use crate::variables::ValueReference;
use crate::status::Status;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, Ordering};

pub type Component = *mut c_void;

pub fn code(s: Status) -> c_int {
    s as c_int
}

pub fn outcome(r: Result<Status, Status>) -> c_int {
    code(r.unwrap_or_else(|s| s))
}

/// The instance behind a component handed in by the importer to a function of FMI `version`.
/// An instance the other version's functions created is refused, with a message to its logger.
///
/// # Safety
/// `c` is NULL or what fmi2Instantiate / fmi3Instantiate* returned (see `from_handle`).
// Inlined with the refusal out of line: this opens every call on the hot path, where a call
// of its own (and the formatting code beside it) cost the plant's get and set 5 ns each.
#[inline]
pub unsafe fn instance<'a, M: Model>(c: Component, version: Version) -> Option<&'a mut Instance<M>> {
    let inst = unsafe { from_handle::<Instance<M>>(c) }?;
    if inst.version != version {
        wrong_version(inst, version);
        return None;
    }
    Some(inst)
}

#[cold]
#[inline(never)]
fn wrong_version<M: Model>(inst: &Instance<M>, version: Version) {
    inst.fail(&format!("fmi{}", version as u8), Status::Error, &format!(
        "an FMI {} function was called with an instance of FMI {}: refused", version as u8, inst.version as u8));
}

/// What a function returns for NULL or a pointer that is no instance of this library: an
/// error, with no logger to tell.
pub fn refused() -> c_int {
    code(Status::Error)
}

/// Run `f` on the instance, with panics caught. A NULL or foreign component gives the Error status
/// (there is no logger to tell).
pub fn with<M: Model>(inst: Option<&mut Instance<M>>, function: &'static str, f: impl FnOnce(&mut Instance<M>) -> c_int) -> c_int {
    let Some(inst) = inst else { return code(Status::Error) };
    match catch_unwind(AssertUnwindSafe(|| f(&mut *inst))) {
        Ok(status) => status,
        Err(_) => {
            panic_caught();
            // Reporting runs outside the first guard, so it gets one of its own.
            code(catch_unwind(AssertUnwindSafe(|| inst.poison(function))).unwrap_or(Status::Error))
        }
    }
}

/// Panics caught at the boundary since the library was loaded. A panic is a bug even when it
/// is caught, and an instance without a logger cannot report one, so the tests read this count.
static CAUGHT_PANICS: AtomicU64 = AtomicU64::new(0);

pub fn panic_caught() {
    CAUGHT_PANICS.fetch_add(1, Ordering::Relaxed);
}

/// The number of panics caught at the C boundary since the library was loaded (the export
/// macro's test hook, exported by debug builds).
pub fn caught_panics() -> u64 {
    CAUGHT_PANICS.load(Ordering::Relaxed)
}

/// The export macro's other test hook: a panic inside the guard every FMI function runs in, so
/// that the tests can see a panic caught, reported and the instance poisoned.
pub unsafe fn panic_for_test<M: Model>(c: Component) -> c_int {
    let inst = unsafe { from_handle::<Instance<M>>(c) };
    with(inst, "fmu_core_panic_for_test", |_| panic!("deliberate panic of the test hook fmu_core_panic_for_test"))
}

/// A slice from a C array; `n == 0` needs no pointer.
#[inline]
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller passes an array of n elements, as the standard requires.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

#[inline]
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: as for `slice`.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

pub unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() { None } else { unsafe { CStr::from_ptr(p) }.to_str().ok() }
}

pub fn null_argument<M: Model>(inst: &Instance<M>, function: &str, what: &str) -> c_int {
    code(inst.fail(function, Status::Error, &format!("{what} is NULL")))
}


/// The value references and the value array of a get or set, both of `n` elements. Inlined:
/// the two slices came back through memory from a call of its own.
#[inline(always)]
pub unsafe fn arrays<'a, T, M: Model>(inst: &Instance<M>, function: &str, vr: *const ValueReference, n: usize, values: *mut T) -> Result<(&'a [ValueReference], &'a mut [T]), c_int> {
    let Some(vrs) = (unsafe { slice(vr, n) }) else { return Err(null_argument(inst, function, "valueReferences")) };
    let Some(values) = (unsafe { slice_mut(values, n) }) else { return Err(null_argument(inst, function, "values")) };
    Ok((vrs, values))
}

/// The bytes of each C string of `strings` (fmi2SetString, fmi3SetString); a NULL one is
/// refused.
pub unsafe fn c_strings<'a, M: Model>(inst: &Instance<M>, function: &str, strings: &[*const c_char]) -> Result<Vec<&'a [u8]>, c_int> {
    strings
        .iter()
        .map(|&p| if p.is_null() { Err(null_argument(inst, function, "values[i]")) } else { Ok(unsafe { CStr::from_ptr(p) }.to_bytes()) })
        .collect()
}


/// The Model Exchange functions that fill an array of the instance's size.
pub unsafe fn fill<M: Model>(inst: &mut Instance<M>, function: &str, p: *mut f64, n: usize, f: fn(&mut Instance<M>, &mut [f64]) -> Outcome) -> c_int {
    match unsafe { slice_mut(p, n) } {
        Some(out) => outcome(f(inst, out)),
        None => null_argument(inst, function, "the array"),
    }
}

// ---------------------------------------------------------------------------------------------
// FMU state, the same in both versions but for the state machine's check (`save`, `restore`)

pub type FmuState = *mut c_void;

/// fmi2GetFMUstate, fmi3GetFMUState: a new snapshot, or the one `*state` holds refilled.
pub unsafe fn get_fmu_state<M: Model>(inst: &mut Instance<M>, function: &str, state: *mut FmuState, save: impl FnOnce(&mut Instance<M>, Option<&mut Snapshot>) -> Result<Option<Box<Snapshot>>, Status>) -> c_int {
    if state.is_null() {
        return null_argument(inst, function, "FMUState");
    }
    // SAFETY: `state` points to the importer's FMUState variable.
    let given = unsafe { *state };
    let reuse = if given.is_null() {
        None
    } else {
        match unsafe { from_handle::<Snapshot>(given) } {
            Some(s) => Some(s),
            None => return code(inst.fail(function, Status::Error, "*FMUState is neither NULL nor a state of this FMU")),
        }
    };
    match save(inst, reuse) {
        Ok(Some(fresh)) => {
            unsafe { *state = into_handle(fresh) };
            code(Status::Ok)
        }
        Ok(None) => code(Status::Ok),
        Err(s) => code(s),
    }
}

/// The snapshot behind an FMU state handed in by the importer.
pub unsafe fn snapshot<'a, M: Model>(inst: &Instance<M>, function: &str, state: FmuState) -> Result<&'a mut Snapshot, c_int> {
    if state.is_null() {
        return Err(null_argument(inst, function, "FMUState"));
    }
    // SAFETY: see from_handle.
    unsafe { from_handle::<Snapshot>(state) }.ok_or_else(|| code(inst.fail(function, Status::Error, "FMUState is not a state of this FMU")))
}

pub unsafe fn set_fmu_state<M: Model>(inst: &mut Instance<M>, function: &str, state: FmuState, restore: impl FnOnce(&mut Instance<M>, &Snapshot) -> Outcome) -> c_int {
    match unsafe { snapshot(inst, function, state) } {
        Ok(snap) => outcome(restore(inst, snap)),
        Err(s) => s,
    }
}

pub unsafe fn free_fmu_state<M: Model>(inst: &Instance<M>, function: &str, state: *mut FmuState) -> c_int {
    // Freeing nothing is a no-op.
    if state.is_null() || unsafe { (*state).is_null() } {
        return code(Status::Ok);
    }
    match unsafe { snapshot(inst, function, *state) } {
        Ok(_) => {
            unsafe {
                free_handle::<Snapshot>(*state);
                *state = std::ptr::null_mut();
            }
            code(Status::Ok)
        }
        Err(s) => s,
    }
}

pub unsafe fn serialized_size<M: Model>(inst: &Instance<M>, function: &str, state: FmuState, size: *mut usize) -> c_int {
    if size.is_null() {
        return null_argument(inst, function, "size");
    }
    match unsafe { snapshot(inst, function, state) } {
        Ok(snap) => {
            unsafe { *size = snap.to_bytes().len() };
            code(Status::Ok)
        }
        Err(s) => s,
    }
}

pub unsafe fn serialize<M: Model>(inst: &Instance<M>, function: &str, state: FmuState, bytes: *mut u8, size: usize) -> c_int {
    let snap = match unsafe { snapshot(inst, function, state) } {
        Ok(s) => s,
        Err(s) => return s,
    };
    let data = snap.to_bytes();
    if size < data.len() {
        return code(inst.fail(function, Status::Error, &format!("size {size} is smaller than the {} bytes needed", data.len())));
    }
    let Some(out) = (unsafe { slice_mut(bytes, data.len()) }) else { return null_argument(inst, function, "serializedState") };
    out.copy_from_slice(&data);
    code(Status::Ok)
}

pub unsafe fn deserialize<M: Model>(inst: &Instance<M>, function: &str, bytes: *const u8, size: usize, state: *mut FmuState) -> c_int {
    if state.is_null() {
        return null_argument(inst, function, "FMUState");
    }
    let Some(data) = (unsafe { slice(bytes, size) }) else { return null_argument(inst, function, "serializedState") };
    let snap = match Snapshot::from_bytes(data, inst.guid()) {
        Ok(s) => s,
        Err(msg) => return code(inst.fail(function, Status::Error, &msg)),
    };
    // Checked against this instance now, so that setting the state cannot fail later.
    if let Err(s) = inst.check_state(function, &snap) {
        return code(s);
    }
    let given = unsafe { *state };
    if !given.is_null() {
        match unsafe { from_handle::<Snapshot>(given) } {
            Some(existing) => {
                *existing = snap;
                return code(Status::Ok);
            }
            None => return code(inst.fail(function, Status::Error, "*FMUState is neither NULL nor a state of this FMU")),
        }
    }
    unsafe { *state = into_handle(Box::new(snap)) };
    code(Status::Ok)
}

/// fmi2SetDebugLogging, fmi3SetDebugLogging: the category names as text, then `set`.
pub unsafe fn debug_logging<M: Model>(inst: &mut Instance<M>, function: &str, on: bool, n: usize, categories: *const *const c_char, set: impl FnOnce(&mut Instance<M>, bool, &[&str]) -> Outcome) -> c_int {
    let Some(ptrs) = (unsafe { slice(categories, n) }) else { return null_argument(inst, function, "categories") };
    let mut names: [&str; 16] = [""; 16];
    if ptrs.len() > names.len() {
        return code(inst.fail(function, Status::Error, &format!("{} categories given; there are only {}", ptrs.len(), crate::logger::CATEGORIES.len())));
    }
    for (slot, &p) in names.iter_mut().zip(ptrs) {
        match unsafe { text(p) } {
            Some(s) => *slot = s,
            None => return null_argument(inst, function, "a category name"),
        }
    }
    outcome(set(inst, on, &names[..ptrs.len()]))
}

/// State-machine functions of one interface that check the state and hand the call to the
/// core under their own name: `name(args) = "fmiXName", Interface, mask => core_method;`. Both
/// skins' `machine` modules declare their pass-through functions with it.
/// `Any` for the functions of both interfaces.
macro_rules! checked_calls {
    ($($(#[$doc:meta])* $name:ident($($arg:ident: $ty:ty),*) -> $ret:ty = $f:literal, $interface:ident, $mask:expr => $core:ident;)*) => {$(
        $(#[$doc])*
        pub fn $name<M: Model>(inst: &mut Instance<M>, $($arg: $ty),*) -> $ret {
            $crate::skin::checked_calls!(@check inst, $f, $interface, $mask);
            inst.$core($f, $($arg),*)
        }
    )*};
    (@check $inst:ident, $f:literal, Any, $mask:expr) => { $inst.check($f, $mask)? };
    (@check $inst:ident, $f:literal, $interface:ident, $mask:expr) => { $inst.check_for($f, Interface::$interface, $mask)? };
}
pub(crate) use checked_calls;

/// A state machine's transition of one interface: checked, then `to` (or no change).
pub fn transition<M: Model>(inst: &mut Instance<M>, function: &str, interface: Interface, mask: u32, to: Option<State>) -> Outcome {
    inst.check_for(function, interface, mask)?;
    if let Some(to) = to {
        inst.state = to;
    }
    Ok(Status::Ok)
}

/// fmi2FreeInstance, fmi3FreeInstance: an instance of the version's own is freed if the state
/// machine lets it (`may_free`); NULL, a foreign pointer or the other version's is left alone.
pub unsafe fn free_instance<M: Model>(c: Component, version: Version, may_free: fn(&Instance<M>) -> bool) {
    let freed = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: see from_handle; a freed pointer is refused if it is used again.
        if let Some(inst) = unsafe { instance(c, version) }
            && may_free(inst)
        {
            inst.logger.log(Status::Ok, "instance freed");
            unsafe { free_handle::<Instance<M>>(c) };
        }
    }));
    if freed.is_err() {
        panic_caught();
    }
}

/// fmi2Terminate, fmi3Terminate.
pub fn terminate<M: Model>(inst: &mut Instance<M>, function: &str, mask: u32) -> Outcome {
    inst.check(function, mask)?;
    inst.state = State::Terminated;
    inst.logger.log(Status::Ok, &format!("terminated at t = {}", inst.time()));
    Ok(Status::Ok)
}

/// fmi2ExitInitializationMode, fmi3ExitInitializationMode: to the first state after
/// initialization, of Co-Simulation or Model Exchange.
pub fn exit_initialization<M: Model>(inst: &mut Instance<M>, function: &str, mask: u32, co_simulation: State, model_exchange: State) -> Outcome {
    inst.check(function, mask)?;
    inst.exit_initialization(function)?;
    inst.state = match inst.interface {
        Interface::CoSimulation => co_simulation,
        Interface::ModelExchange => model_exchange,
    };
    Ok(Status::Ok)
}

/// What an instantiation needs besides the importer's strings.
pub struct Creation {
    pub function: &'static str,
    pub version: Version,
    /// The argument's name in the version's header.
    pub token_name: &'static str,
    pub interface: Result<Interface, String>,
    /// What the interface itself refuses, checked once the model is known.
    pub refusal: Option<String>,
    /// FMI 3.0 Co-Simulation with eventModeUsed.
    pub event_mode: bool,
}

/// One model a library exports, as `instantiate` sees it: its tokens and how to create it.
pub struct Entry {
    pub info: &'static ModelInfo,
    pub tokens: [&'static str; 2],
    pub create: fn(&Creation, Interface, Logger, bool) -> Component,
}

impl Entry {
    pub const fn of<M: Model>() -> Entry {
        Entry { info: M::INFO, tokens: [Instance::<M>::GUID, Instance::<M>::INSTANTIATION_TOKEN], create: create::<M> }
    }

    fn token(&self, version: Version) -> &'static str {
        self.tokens[(version == Version::Fmi3) as usize]
    }
}

fn create<M: Model>(how: &Creation, interface: Interface, logger: Logger, logging_on: bool) -> Component {
    let mut inst = Box::new(Instance::<M>::new(interface, logger, logging_on));
    inst.version = how.version;
    if how.event_mode {
        inst.use_event_mode();
    }
    into_handle(inst)
}

/// fmi2Instantiate, fmi3Instantiate*: a new instance of the model among `models` whose token
/// (GUID, instantiationToken) the importer passes, or NULL with the reason logged.
pub unsafe fn instantiate(how: Creation, models: &[Entry], name: *const c_char, token: *const c_char, logger: impl FnOnce(&str) -> Logger, logging_on: bool) -> Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = unsafe { text(name) };
        let logger = logger(name.unwrap_or(""));
        let refuse = |msg: &str| {
            logger.log(Status::Error, &format!("{}: {msg}", how.function));
            std::ptr::null_mut()
        };
        if name.is_none_or(|n| n.trim().is_empty()) {
            return refuse("instanceName is NULL or empty");
        }
        let Some(given) = (unsafe { text(token) }) else { return refuse(&format!("{} is NULL", how.token_name)) };
        let Some(entry) = models.iter().find(|m| m.token(how.version) == given) else {
            return refuse(&format!("unknown {} {given}: this binary serves {}", how.token_name,
                models.iter().map(|m| format!("{} {}", m.info.model_identifier, m.token(how.version))).collect::<Vec<_>>().join(", ")));
        };
        let interface = match &how.interface {
            Ok(i) => *i,
            Err(msg) => return refuse(msg),
        };
        if let Some(msg) = &how.refusal {
            return refuse(msg);
        }
        let declared = match interface {
            Interface::ModelExchange => entry.info.interfaces.model_exchange,
            Interface::CoSimulation => entry.info.interfaces.co_simulation,
        };
        if !declared {
            return refuse(&format!("{} is not exported for {interface:?}", entry.info.model_identifier));
        }
        if let Err(msg) = entry.info.check_layout() {
            return refuse(&format!("the variable table of {} is wrong: {msg}", entry.info.model_identifier));
        }
        (entry.create)(&how, interface, logger, logging_on)
    }));
    result.unwrap_or_else(|_| {
        panic_caught();
        std::ptr::null_mut()
    })
}
