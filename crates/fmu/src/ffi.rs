//! The 34 FMI 2.0 functions a co-simulation importer binds (common + CS).
//!
//! Layers: `extern "C"` function → `call` (registry check, panic boundary, logging)
//! → a safe [`Instance`] method. Every body runs inside `catch_unwind`; a pointer
//! that is not a live instance (or FMU state) of this library is refused, not used.

use crate::instance::{Instance, Phase, Snapshot};
use crate::types::*;
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex, RwLock};

/// Live instances by the address handed to the master. The registry is locked only
/// to look an instance up, add or remove it; each call then holds that instance's
/// own lock, so planning in one instance never blocks another's calls.
static INSTANCES: RwLock<Option<HashMap<usize, Arc<Cell>>>> = RwLock::new(None);
/// Live FMU states and the instance that made each: only that instance may use or
/// free one, and fmi2FreeInstance frees the states its instance made (the standard:
/// it frees everything the FMU allocated).
static STATES: Mutex<Option<HashMap<usize, usize>>> = Mutex::new(None);

type Cell = Mutex<Instance>;

thread_local! {
    /// Instances this thread is inside a call of: a logger callback that calls back
    /// into one of them is refused instead of deadlocking on its lock.
    static IN_CALL: RefCell<Vec<usize>> = const { RefCell::new(Vec::new()) };
}

fn lookup(c: Component) -> Option<Arc<Cell>> {
    INSTANCES.read().ok()?.as_ref()?.get(&(c as usize)).cloned()
}

fn registered(c: Component) -> bool {
    lookup(c).is_some()
}

/// Leaves the thread's in-call list when dropped (also on unwinding).
struct Entered(usize);

impl Drop for Entered {
    fn drop(&mut self) {
        IN_CALL.with(|v| {
            let mut v = v.borrow_mut();
            if let Some(k) = v.iter().rposition(|&x| x == self.0) {
                v.remove(k);
            }
        });
    }
}

/// Runs `f` on the instance behind `c`, turning errors into logged fmi2Error and
/// panics into fmi2Fatal. The call owns a reference to the instance, so
/// fmi2FreeInstance (from another thread, or from the logger) cannot pull it away
/// mid-call: it is dropped when the last call on it returns.
fn call(c: Component, what: &str, f: impl FnOnce(&mut Instance) -> Result<Status, String>) -> Status {
    let Some(cell) = lookup(c) else {
        return Status::Error; // not ours (or already freed): nothing to log to
    };
    let key = c as usize;
    if IN_CALL.with(|v| v.borrow().contains(&key)) {
        // Re-entered from this instance's own logger: its state is mid-change.
        return Status::Error;
    }
    IN_CALL.with(|v| v.borrow_mut().push(key));
    let _entered = Entered(key);
    let mut inst = match cell.lock() {
        Ok(g) => g,
        Err(p) => {
            let mut g = p.into_inner();
            g.phase = Phase::Error;
            g
        }
    };
    let res = catch_unwind(AssertUnwindSafe(|| f(&mut inst)));
    match res {
        Ok(Ok(s)) => s,
        Ok(Err(msg)) => {
            inst.log(Status::Error, "logStatusError", &format!("{what}: {msg}"));
            Status::Error
        }
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            inst.phase = Phase::Error;
            inst.log(Status::Fatal, "logStatusFatal", &format!("{what}: internal error: {msg}"));
            Status::Fatal
        }
    }
}

unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() { None } else { Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()) }
}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err("NULL array".into());
    }
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err("NULL array".into());
    }
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn guard_ptr<T>(f: impl FnOnce() -> *const T) -> *const T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(std::ptr::null())
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetDebugLogging(c: Component, on: Boolean, _n: usize, _categories: *const FmiString) -> Status {
    call(c, "fmi2SetDebugLogging", |i| {
        i.logging = on != 0;
        Ok(Status::Ok)
    })
}

/// Logs through the master's callbacks before an instance exists.
fn log_early(cb: Option<&CallbackFunctions>, name: &str, msg: &str) {
    if let Some(logger) = cb.and_then(|c| c.logger) {
        let (n, m) = (
            CString::new(name.replace('\0', "")).unwrap_or_default(),
            CString::new(msg.replace('\0', " ")).unwrap_or_default(),
        );
        // SAFETY: the master's logger, "%s" with one C string.
        unsafe {
            logger(
                cb.unwrap().component_environment,
                n.as_ptr(),
                Status::Error,
                c"logStatusError".as_ptr(),
                c"%s".as_ptr(),
                m.as_ptr(),
            )
        };
    }
}

/// # Safety
/// C strings must be NUL-terminated or NULL; `functions` must be NULL or valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    name: FmiString,
    kind: c_int,
    guid: FmiString,
    resources: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging: Boolean,
) -> Component {
    guard_ptr(|| {
        let cb = unsafe { functions.as_ref() };
        let name = unsafe { text(name) }.unwrap_or_default();
        let fail = |msg: &str| {
            log_early(cb, &name, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null()
        };
        let Some(cb) = cb else { return fail("callback functions are NULL") };
        if kind != CO_SIMULATION {
            return fail("this FMU supports co-simulation only (fmuType must be fmi2CoSimulation)");
        }
        let (Some(guid), Some(res)) = (unsafe { text(guid) }, unsafe { text(resources) }) else {
            return fail("GUID or resource location is NULL");
        };
        match Instance::new(&name, &guid, &res, cb, logging != 0) {
            Ok(inst) => {
                let cell = Arc::new(Mutex::new(inst));
                let p = Arc::as_ptr(&cell);
                match INSTANCES.write() {
                    Ok(mut g) => {
                        g.get_or_insert_with(HashMap::new).insert(p as usize, cell);
                        p as *const _
                    }
                    Err(_) => std::ptr::null(),
                }
            }
            Err(e) => fail(&e),
        }
    }) as Component
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeInstance(c: Component) {
    let _ = catch_unwind(|| {
        // Removed under the registry lock, dropped after it: a call still running on
        // the instance keeps it alive until it returns.
        let removed = INSTANCES.write().ok().and_then(|mut g| g.as_mut()?.remove(&(c as usize)));
        if removed.is_some() {
            free_states_of(c);
        }
        drop(removed);
    });
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    tol_defined: Boolean,
    _tol: Real,
    start: Real,
    stop_defined: Boolean,
    stop: Real,
) -> Status {
    let _ = tol_defined;
    call(c, "fmi2SetupExperiment", |i| {
        i.setup_experiment(start, (stop_defined != 0).then_some(stop)).map(|_| Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    call(c, "fmi2EnterInitializationMode", |i| i.enter_initialization().map(|_| Status::Ok))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    call(c, "fmi2ExitInitializationMode", |i| i.exit_initialization().map(|_| Status::Ok))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    call(c, "fmi2Terminate", |i| i.terminate().map(|_| Status::Ok))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    call(c, "fmi2Reset", |i| {
        i.reset();
        Ok(Status::Ok)
    })
}

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident, $conv:expr) => {
        /// # Safety
        /// `vr` and `value` must point to `n` elements (or be NULL with n = 0).
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: Component, vr: *const ValueReference, n: usize, value: *mut $t) -> Status {
            call(c, stringify!($name), |i| {
                let (vr, out) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
                for (r, o) in vr.iter().zip(out.iter_mut()) {
                    *o = $conv(i.$method(*r)?);
                }
                Ok(Status::Ok)
            })
        }
    };
}
getter!(fmi2GetReal, Real, get_real, |v| v);
getter!(fmi2GetInteger, Integer, get_integer, |v| v);
getter!(fmi2GetBoolean, Boolean, get_boolean, |v: bool| v as Boolean);

/// # Safety
/// `vr` and `value` must point to `n` elements (or be NULL with n = 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *mut FmiString,
) -> Status {
    call(c, "fmi2GetString", |i| {
        let (vr, out) = unsafe { (slice(vr, n)?, slice_mut(value, n)?) };
        i.strings.clear();
        for r in vr {
            let s = i.get_string(*r)?;
            i.strings.push(CString::new(s).unwrap_or_default());
        }
        for (o, s) in out.iter_mut().zip(&i.strings) {
            *o = s.as_ptr();
        }
        Ok(Status::Ok)
    })
}

macro_rules! setter {
    ($name:ident, $t:ty, $method:ident, $conv:expr) => {
        /// # Safety
        /// `vr` and `value` must point to `n` elements (or be NULL with n = 0).
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: Component, vr: *const ValueReference, n: usize, value: *const $t) -> Status {
            call(c, stringify!($name), |i| {
                let (vr, vals) = unsafe { (slice(vr, n)?, slice(value, n)?) };
                for (r, v) in vr.iter().zip(vals) {
                    i.$method(*r, $conv(*v))?;
                }
                Ok(Status::Ok)
            })
        }
    };
}
setter!(fmi2SetReal, Real, set_real, |v| v);
setter!(fmi2SetInteger, Integer, set_integer, |v| v);
setter!(fmi2SetBoolean, Boolean, set_boolean, |v: Boolean| v != 0);

/// # Safety
/// `vr` and `value` must point to `n` elements; each string NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *const FmiString,
) -> Status {
    call(c, "fmi2SetString", |i| {
        let (vr, vals) = unsafe { (slice(vr, n)?, slice(value, n)?) };
        for (r, v) in vr.iter().zip(vals) {
            let s = unsafe { text(*v) }.ok_or("NULL string")?;
            i.set_string(*r, &s)?;
        }
        Ok(Status::Ok)
    })
}

fn new_state(owner: Component, s: Snapshot) -> FmuState {
    let p = Box::into_raw(Box::new(s));
    if let Ok(mut g) = STATES.lock() {
        g.get_or_insert_with(HashMap::new).insert(p as usize, owner as usize);
    }
    p as FmuState
}

/// Frees every state `owner` made and the master did not free.
fn free_states_of(owner: Component) {
    let Ok(mut g) = STATES.lock() else { return };
    let Some(map) = g.as_mut() else { return };
    let mine: Vec<usize> = map.iter().filter(|(_, o)| **o == owner as usize).map(|(s, _)| *s).collect();
    for s in mine {
        map.remove(&s);
        // SAFETY: registered (from Box::into_raw in new_state) and now unregistered.
        drop(unsafe { Box::from_raw(s as *mut Snapshot) });
    }
}

/// The snapshot behind a registered FMU state pointer that instance `c` made.
fn state_ptr(c: Component, s: FmuState) -> Result<*mut Snapshot, String> {
    let owner = STATES.lock().ok().and_then(|g| g.as_ref()?.get(&(s as usize)).copied());
    match owner {
        None => Err("not an FMU state of this FMU (or already freed)".into()),
        Some(o) if o != c as usize => Err("this FMU state belongs to another instance".into()),
        Some(_) => Ok(s as *mut Snapshot),
    }
}

fn state_ref<'a>(c: Component, s: FmuState) -> Result<&'a Snapshot, String> {
    // SAFETY: registered states come from Box::into_raw in new_state; only their
    // owner's calls (serialised by its lock) reach them.
    state_ptr(c, s).map(|p| unsafe { &*p })
}

/// # Safety
/// `state` must be a valid pointer to an fmi2FMUstate variable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut FmuState) -> Status {
    call(c, "fmi2GetFMUstate", |i| {
        let out = unsafe { state.as_mut() }.ok_or("NULL state pointer")?;
        if !out.is_null() {
            // Overwrite an existing state in place, as the standard allows.
            let old = state_ptr(c, *out)?;
            // SAFETY: a live snapshot from Box::into_raw; the master owns no reference into it.
            unsafe { *old = i.snapshot() };
        } else {
            *out = new_state(c, i.snapshot());
        }
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(c: Component, state: FmuState) -> Status {
    call(c, "fmi2SetFMUstate", |i| {
        let s = state_ref(c, state)?.clone();
        i.restore(&s).map(|_| Status::Ok)
    })
}

/// # Safety
/// `state` must be a valid pointer to an fmi2FMUstate variable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut FmuState) -> Status {
    call(c, "fmi2FreeFMUstate", |_| {
        let slot = unsafe { state.as_mut() }.ok_or("NULL state pointer")?;
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        state_ptr(c, *slot)?;
        let removed = STATES
            .lock()
            .map(|mut g| g.as_mut().is_some_and(|h| h.remove(&(*slot as usize)).is_some()))
            .unwrap_or(false);
        if !removed {
            return Err("not an FMU state of this FMU (or already freed)".into());
        }
        // SAFETY: it was registered (came from Box::into_raw) and is now unregistered.
        drop(unsafe { Box::from_raw(*slot as *mut Snapshot) });
        *slot = std::ptr::null_mut();
        Ok(Status::Ok)
    })
}

/// # Safety
/// `size` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: Component, state: FmuState, size: *mut usize) -> Status {
    call(c, "fmi2SerializedFMUstateSize", |_| {
        let n = state_ref(c, state)?.serialize().len();
        *unsafe { size.as_mut() }.ok_or("NULL size pointer")? = n;
        Ok(Status::Ok)
    })
}

/// # Safety
/// `bytes` must point to `size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: Component, state: FmuState, bytes: *mut Byte, size: usize) -> Status {
    call(c, "fmi2SerializeFMUstate", |_| {
        let data = state_ref(c, state)?.serialize();
        if size < data.len() {
            return Err(format!("buffer of {size} bytes is too small for {} bytes", data.len()));
        }
        let out = unsafe { slice_mut(bytes as *mut u8, size)? };
        out[..data.len()].copy_from_slice(&data);
        Ok(Status::Ok)
    })
}

/// # Safety
/// `bytes` must point to `size` readable bytes; `state` to an fmi2FMUstate variable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const Byte,
    size: usize,
    state: *mut FmuState,
) -> Status {
    call(c, "fmi2DeSerializeFMUstate", |_| {
        let data = unsafe { slice(bytes as *const u8, size)? };
        let snap = Snapshot::deserialize(data)?;
        let out = unsafe { state.as_mut() }.ok_or("NULL state pointer")?;
        *out = new_state(c, snap);
        Ok(Status::Ok)
    })
}

fn unsupported(c: Component, what: &str, why: &str) -> Status {
    call(c, what, |_| Err(why.into()))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _u: *const ValueReference,
    _nu: usize,
    _k: *const ValueReference,
    _nk: usize,
    _dk: *const Real,
    _du: *mut Real,
) -> Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "not provided (providesDirectionalDerivative=false; the FMU has no inputs)",
    )
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _o: *const Integer,
    _v: *const Real,
) -> Status {
    unsupported(c, "fmi2SetRealInputDerivatives", "the FMU has no inputs")
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _o: *const Integer,
    _v: *mut Real,
) -> Status {
    unsupported(c, "fmi2GetRealOutputDerivatives", "not provided (maxOutputDerivativeOrder=0)")
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2DoStep(c: Component, current: Real, step: Real, _no_set_prior: Boolean) -> Status {
    call(c, "fmi2DoStep", |i| i.do_step(current, step).map(|_| Status::Ok))
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
    unsupported(c, "fmi2CancelStep", "fmi2DoStep never returns fmi2Pending, so there is no step to cancel")
}

/// # Safety
/// `value` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: Component, kind: c_int, value: *mut Status) -> Status {
    call(c, "fmi2GetStatus", |_| {
        let v = unsafe { value.as_mut() }.ok_or("NULL value pointer")?;
        if kind == DO_STEP_STATUS {
            *v = Status::Ok;
            Ok(Status::Ok)
        } else {
            Ok(Status::Discard)
        }
    })
}

/// # Safety
/// `value` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut Real) -> Status {
    call(c, "fmi2GetRealStatus", |i| {
        let v = unsafe { value.as_mut() }.ok_or("NULL value pointer")?;
        if kind == LAST_SUCCESSFUL_TIME {
            *v = i.time();
            Ok(Status::Ok)
        } else {
            Ok(Status::Discard)
        }
    })
}

/// # Safety
/// `value` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Component, _kind: c_int, value: *mut Integer) -> Status {
    call(c, "fmi2GetIntegerStatus", |_| {
        unsafe { value.as_mut() }.ok_or("NULL value pointer")?;
        Ok(Status::Discard)
    })
}

/// # Safety
/// `value` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, value: *mut Boolean) -> Status {
    call(c, "fmi2GetBooleanStatus", |i| {
        let v = unsafe { value.as_mut() }.ok_or("NULL value pointer")?;
        if kind == TERMINATED {
            *v = (i.phase == Phase::Terminated) as Boolean;
            Ok(Status::Ok)
        } else {
            Ok(Status::Discard)
        }
    })
}

/// # Safety
/// `value` must be a valid pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(c: Component, kind: c_int, value: *mut FmiString) -> Status {
    call(c, "fmi2GetStringStatus", |_| {
        let v = unsafe { value.as_mut() }.ok_or("NULL value pointer")?;
        if kind == PENDING_STATUS {
            *v = c"".as_ptr();
            Ok(Status::Ok)
        } else {
            Ok(Status::Discard)
        }
    })
}

/// Whether `c` is a live instance of this library (for tests).
pub fn is_instance(c: Component) -> bool {
    registered(c)
}
