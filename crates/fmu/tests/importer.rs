//! A small FMI 2.0 importer: loads the built shared library with libloading and
//! drives it the way a co-simulation master does.
#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use cotopp_fmu::types::{CallbackFunctions, Component, Status};
use libloading::{Library, Symbol};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The cdylib next to the test binary's deps folder (target/<profile>/). `cargo test`
/// does not rebuild it: tests/run.sh runs `cargo build --workspace` first.
fn library_path() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join("libcotopp_fmu.so")
}

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The logger is variadic in C; with the "%s" format cotopp always uses, the
/// message is the sixth argument, which the x86-64 SysV ABI passes like a fixed one.
extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _cat: *const c_char,
    _fmt: *const c_char,
    msg: *const c_char,
) {
    let m = unsafe { CStr::from_ptr(msg) }.to_string_lossy().into_owned();
    LOG.lock().unwrap().push(m);
}

/// The variadic logger type the FMI header declares (the non-Option of `Logger`).
type VariadicLogger = unsafe extern "C" fn(
    *mut c_void,
    *const std::ffi::c_char,
    cotopp_fmu::types::Status,
    *const std::ffi::c_char,
    *const std::ffi::c_char,
    ...
);

fn callbacks() -> CallbackFunctions {
    CallbackFunctions {
        // SAFETY: see `logger`; same argument registers as the variadic call.
        logger: Some(unsafe { std::mem::transmute::<*const (), VariadicLogger>(logger as *const ()) }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn logged(needle: &str) -> bool {
    LOG.lock().unwrap().iter().any(|m| m.contains(needle))
}

/// An unpacked FMU folder: resources/ with the reference script and its layout.
fn resources(tag: &str) -> (PathBuf, cotopp_fmi::variables::Layout) {
    let dir =
        std::env::temp_dir().join(format!("cotopp-fmu-{tag}-{}", std::process::id())).join("resources with space");
    let layout = cotopp_fmi::package::write_reference_resources(&dir).unwrap();
    (dir, layout)
}

fn file_uri(p: &Path) -> String {
    format!("file://{}", p.display().to_string().replace(' ', "%20"))
}

struct Fmu {
    lib: Library,
}

type Vr = c_uint;

impl Fmu {
    fn load() -> Self {
        let p = library_path();
        assert!(p.exists(), "{} missing: the cdylib is built with the tests", p.display());
        Fmu { lib: unsafe { Library::new(p).unwrap() } }
    }
    fn sym<T>(&self, name: &str) -> Symbol<'_, T> {
        unsafe { self.lib.get(name.as_bytes()).unwrap_or_else(|e| panic!("{name}: {e}")) }
    }
    fn instantiate(&self, name: &str, guid: &str, uri: &str) -> Component {
        let f: Symbol<
            unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const CallbackFunctions,
                c_int,
                c_int,
            ) -> Component,
        > = self.sym("fmi2Instantiate");
        let (n, g, u) = (CString::new(name).unwrap(), CString::new(guid).unwrap(), CString::new(uri).unwrap());
        let cb = callbacks();
        unsafe { f(n.as_ptr(), 1, g.as_ptr(), u.as_ptr(), &cb, 0, 0) }
    }
    fn status0(&self, name: &str, c: Component) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component) -> Status> = self.sym(name);
        unsafe { f(c) }
    }
    fn setup(&self, c: Component, t0: f64) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> Status> =
            self.sym("fmi2SetupExperiment");
        unsafe { f(c, 0, 0.0, t0, 0, 0.0) }
    }
    fn init(&self, c: Component, t0: f64) -> Status {
        assert_eq!(self.setup(c, t0), Status::Ok);
        assert_eq!(self.status0("fmi2EnterInitializationMode", c), Status::Ok);
        self.status0("fmi2ExitInitializationMode", c)
    }
    fn get_real(&self, c: Component, vr: &[Vr]) -> (Status, Vec<f64>) {
        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status> = self.sym("fmi2GetReal");
        let mut v = vec![0.0; vr.len()];
        let s = unsafe { f(c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) };
        (s, v)
    }
    fn set_real(&self, c: Component, vr: Vr, v: f64) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> Status> =
            self.sym("fmi2SetReal");
        unsafe { f(c, &vr, 1, &v) }
    }
    fn set_string(&self, c: Component, vr: Vr, v: &str) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *const *const c_char) -> Status> =
            self.sym("fmi2SetString");
        let s = CString::new(v).unwrap();
        let p = s.as_ptr();
        unsafe { f(c, &vr, 1, &p) }
    }
    fn get_bool(&self, c: Component, vr: Vr) -> (Status, bool) {
        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status> =
            self.sym("fmi2GetBoolean");
        let mut v = 0;
        let s = unsafe { f(c, &vr, 1, &mut v) };
        (s, v != 0)
    }
    fn set_integer(&self, c: Component, vr: Vr, v: c_int) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> Status> =
            self.sym("fmi2SetInteger");
        unsafe { f(c, &vr, 1, &v) }
    }
    fn get_state(&self, c: Component, st: &mut *mut c_void) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *mut *mut c_void) -> Status> = self.sym("fmi2GetFMUstate");
        unsafe { f(c, st) }
    }
    fn set_state(&self, c: Component, st: *mut c_void) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *mut c_void) -> Status> = self.sym("fmi2SetFMUstate");
        unsafe { f(c, st) }
    }
    fn free_state(&self, c: Component, st: &mut *mut c_void) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *mut *mut c_void) -> Status> = self.sym("fmi2FreeFMUstate");
        unsafe { f(c, st) }
    }
    /// fmi2SerializedFMUstateSize, then fmi2SerializeFMUstate into a buffer of that size.
    fn serialize(&self, c: Component, st: *mut c_void) -> Vec<c_char> {
        let size: Symbol<unsafe extern "C" fn(Component, *mut c_void, *mut usize) -> Status> =
            self.sym("fmi2SerializedFMUstateSize");
        let ser: Symbol<unsafe extern "C" fn(Component, *mut c_void, *mut c_char, usize) -> Status> =
            self.sym("fmi2SerializeFMUstate");
        let mut n = 0;
        assert_eq!(unsafe { size(c, st, &mut n) }, Status::Ok);
        let mut buf = vec![0 as c_char; n];
        assert_eq!(unsafe { ser(c, st, buf.as_mut_ptr(), n) }, Status::Ok);
        buf
    }
    fn deserialize(&self, c: Component, bytes: &[c_char], st: &mut *mut c_void) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, *const c_char, usize, *mut *mut c_void) -> Status> =
            self.sym("fmi2DeSerializeFMUstate");
        unsafe { f(c, bytes.as_ptr(), bytes.len(), st) }
    }
    fn step(&self, c: Component, t: f64, h: f64) -> Status {
        let f: Symbol<unsafe extern "C" fn(Component, f64, f64, c_int) -> Status> = self.sym("fmi2DoStep");
        unsafe { f(c, t, h, 1) }
    }
    fn free(&self, c: Component) {
        let f: Symbol<unsafe extern "C" fn(Component)> = self.sym("fmi2FreeInstance");
        unsafe { f(c) }
    }
}

fn all_outputs(layout: &cotopp_fmi::variables::Layout) -> Vec<Vr> {
    (0..layout.real_outputs() as Vr).collect()
}

#[test]
fn exports_every_function_an_importer_binds() {
    let fmu = Fmu::load();
    for name in [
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
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ] {
        let _: Symbol<unsafe extern "C" fn()> = fmu.sym(name);
    }
    let v: Symbol<unsafe extern "C" fn() -> *const c_char> = fmu.sym("fmi2GetVersion");
    let p: Symbol<unsafe extern "C" fn() -> *const c_char> = fmu.sym("fmi2GetTypesPlatform");
    unsafe {
        assert_eq!(CStr::from_ptr(v()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(p()).to_str().unwrap(), "default");
    }
}

#[test]
fn steps_reproduce_the_plan_exactly_at_any_step_size() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("steps");
    let c = fmu.instantiate("a", &layout.guid, &file_uri(&dir));
    assert!(!c.is_null());
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let (_, d) = fmu.get_real(c, &[layout.vr_duration()]);
    let task = cotopp_script::load(&dir.join("paper1989.rhai")).unwrap();
    let plan = cotopp::plan::plan(&task, &Default::default()).unwrap();
    assert!((d[0] - plan.duration()).abs() < 1e-15, "{} vs {}", d[0], plan.duration());
    let outs = all_outputs(&layout);
    let mut t = 0.0;
    let mut expect = vec![0.0; outs.len()];
    // Irregular steps, well past the end of the motion.
    for k in 0..400 {
        let h = 0.0003 + 0.0021 * ((k * 7919) % 13) as f64 / 13.0;
        assert_eq!(fmu.step(c, t, h), Status::Ok);
        t += h;
        let (s, got) = fmu.get_real(c, &outs);
        assert_eq!(s, Status::Ok);
        let done = plan.write_outputs(t, &mut expect);
        assert_eq!(got, expect, "t = {t}");
        assert_eq!(fmu.get_bool(c, 0), (Status::Ok, done));
    }
    assert!(t > plan.duration());
    // After the motion: final pose, at rest.
    let (_, v) = fmu.get_real(c, &[0, 1, 2]);
    assert_eq!(v, vec![1.0, 0.0, 0.0]);
    assert_eq!(fmu.status0("fmi2Terminate", c), Status::Ok);
    fmu.free(c);
}

#[test]
fn start_time_and_torque_scale_take_effect() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("params");
    let c = fmu.instantiate("p", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.set_real(c, layout.vr_start_time(), 0.5), Status::Ok);
    assert_eq!(fmu.set_real(c, layout.vr_torque_scale(), 0.8), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let (_, d) = fmu.get_real(c, &[layout.vr_duration()]);
    let task = cotopp_script::load(&dir.join("paper1989.rhai")).unwrap();
    let p = cotopp::plan::plan(&task, &cotopp::plan::PlanOptions { torque_scale: 0.8, ..Default::default() }).unwrap();
    assert_eq!(d[0], p.duration());
    // Before startTime the outputs hold the start pose.
    assert_eq!(fmu.step(c, 0.0, 0.4), Status::Ok);
    let (_, v) = fmu.get_real(c, &[0, 1, 3]);
    let mut start = vec![0.0; layout.real_outputs()];
    p.write_outputs(0.0, &mut start);
    assert_eq!(v, vec![0.0, 0.0, start[3]]);
    assert_eq!(fmu.step(c, 0.4, 0.2), Status::Ok);
    let (_, v) = fmu.get_real(c, &[0]);
    assert_eq!(v[0], p.trajectory.sample((0.4 + 0.2) - 0.5).s);
    // Integer and String parameters read back.
    let gi: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> Status> = fmu.sym("fmi2GetInteger");
    let gs: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut *const c_char) -> Status> =
        fmu.sym("fmi2GetString");
    let (mut grid, mut task) = (0, std::ptr::null());
    unsafe {
        assert_eq!(gi(c, &0, 1, &mut grid), Status::Ok);
        assert_eq!(gs(c, &0, 1, &mut task), Status::Ok);
        assert_eq!((grid, CStr::from_ptr(task).to_str().unwrap()), (1000, "paper1989.rhai"));
    }
    // Fixed parameters cannot change once initialised.
    assert_eq!(fmu.set_real(c, layout.vr_torque_scale(), 2.0), Status::Error);
    assert!(logged("not allowed in state StepComplete"));
    fmu.free(c);
}

#[test]
fn solver_and_load_sharing_parameters_and_grasp_forces() {
    use cotopp_fmi::variables::vr;
    let fmu = Fmu::load();
    let (dir, layout) = resources("sharing");
    let c = fmu.instantiate("s", &layout.guid, &file_uri(&dir));
    // Bad values are refused with their name; good ones read back.
    assert_eq!(fmu.set_string(c, vr::SOLVER, "simplex"), Status::Error);
    assert!(logged("solver: unknown solver \"simplex\""));
    assert_eq!(fmu.set_string(c, vr::LOAD_SHARING, "squeeze"), Status::Error);
    assert!(logged("loadSharing: unknown load sharing"));
    assert_eq!(fmu.set_string(c, vr::SOLVER, "reachability"), Status::Ok);
    assert_eq!(fmu.set_string(c, vr::LOAD_SHARING, "optimal"), Status::Ok);
    let gs: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut *const c_char) -> Status> =
        fmu.sym("fmi2GetString");
    let vrs = [vr::SOLVER, vr::LOAD_SHARING];
    let mut got = [std::ptr::null(); 2];
    unsafe {
        assert_eq!(gs(c, vrs.as_ptr(), 2, got.as_mut_ptr()), Status::Ok);
        assert_eq!(
            (CStr::from_ptr(got[0]).to_str().unwrap(), CStr::from_ptr(got[1]).to_str().unwrap()),
            ("reachability", "optimal")
        );
    }
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let task = cotopp_script::load(&dir.join("paper1989.rhai")).unwrap();
    let opt = cotopp::plan::PlanOptions {
        algorithm: cotopp::topp::Solver::Reachability,
        load_sharing: cotopp::plan::LoadSharing::Optimal,
        ..Default::default()
    };
    let plan = cotopp::plan::plan(&task, &opt).unwrap();
    let (_, d) = fmu.get_real(c, &[layout.vr_duration()]);
    assert_eq!(d[0], plan.duration());
    let outs = all_outputs(&layout);
    let names: Vec<String> = layout
        .variables()
        .into_iter()
        .filter(|v| v.causality == "output" && v.kind == cotopp_fmi::variables::Kind::Real)
        .map(|v| v.name)
        .collect();
    let fz: Vec<usize> =
        ["arm1.f[3]", "arm2.f[3]"].iter().map(|n| names.iter().position(|m| m == n).unwrap()).collect();
    let mut expect = vec![0.0; outs.len()];
    let mut t = 0.0;
    for _ in 0..300 {
        assert_eq!(fmu.step(c, t, 0.001), Status::Ok);
        t += 0.001;
        let (_, v) = fmu.get_real(c, &outs);
        plan.write_outputs(t, &mut expect);
        assert_eq!(v, expect, "t = {t}");
        // The object moves in a horizontal plane: the arms carry exactly its weight.
        assert!((v[fz[0]] + v[fz[1]] - 9.81).abs() < 1e-9, "t = {t}: {} + {}", v[fz[0]], v[fz[1]]);
    }
    fmu.free(c);
    // Optimal sharing with the phase-plane solver (two point grasps: one internal force).
    let c = fmu.instantiate("s2", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.set_string(c, vr::LOAD_SHARING, "optimal"), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let opt = cotopp::plan::PlanOptions { load_sharing: cotopp::plan::LoadSharing::Optimal, ..Default::default() };
    let (_, d) = fmu.get_real(c, &[layout.vr_duration()]);
    assert_eq!(d[0], cotopp::plan::plan(&task, &opt).unwrap().duration());
    assert!(d[0] < plan.duration(), "the phase plane's optimal sharing is faster than reachability's");
    fmu.free(c);
}

#[test]
fn misuse_is_an_error_never_a_crash() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("misuse");
    let uri = file_uri(&dir);
    // NULL and foreign pointers.
    assert_eq!(fmu.status0("fmi2EnterInitializationMode", std::ptr::null_mut()), Status::Error);
    let mut junk = [0u8; 64];
    assert_eq!(fmu.status0("fmi2Terminate", junk.as_mut_ptr() as Component), Status::Error);
    fmu.free(std::ptr::null_mut());
    // Wrong GUID, bad resource location, model exchange.
    assert!(fmu.instantiate("g", "{0000}", &uri).is_null());
    assert!(logged("GUID mismatch"));
    assert!(fmu.instantiate("r", &layout.guid, "relative/path").is_null());
    let c = fmu.instantiate("m", &layout.guid, &uri);
    // Calls in the wrong state.
    assert_eq!(fmu.step(c, 0.0, 0.1), Status::Error);
    assert!(logged("fmi2DoStep is not allowed in state Instantiated"));
    assert_eq!(fmu.get_real(c, &[0]).0, Status::Error);
    assert_eq!(fmu.status0("fmi2ExitInitializationMode", c), Status::Error);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    // Unknown references, outputs set, bad steps.
    assert_eq!(fmu.get_real(c, &[9999]).0, Status::Error);
    assert!(logged("unknown Real value reference 9999"));
    assert_eq!(fmu.set_real(c, 0, 1.0), Status::Error);
    assert!(logged("'s' is not a parameter"));
    let getr: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status> = fmu.sym("fmi2GetReal");
    assert_eq!(unsafe { getr(c, std::ptr::null(), 3, std::ptr::null_mut()) }, Status::Error);
    assert_eq!(fmu.step(c, 0.0, -0.1), Status::Error);
    assert_eq!(fmu.status0("fmi2Reset", c), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    assert_eq!(fmu.step(c, 0.5, 0.1), Status::Error);
    assert!(logged("does not match the FMU's time"));
    assert_eq!(fmu.status0("fmi2CancelStep", c), Status::Error);
    // Refused calls leave the state alone; reset starts over.
    assert_eq!(fmu.step(c, 0.0, 0.1), Status::Ok);
    assert_eq!(fmu.status0("fmi2Reset", c), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    assert_eq!(fmu.step(c, 0.0, 0.1), Status::Ok);
    fmu.free(c);
    // Using a freed instance is refused.
    assert_eq!(fmu.step(c, 0.1, 0.1), Status::Error);
    fmu.free(c);
}

#[test]
fn a_bad_task_script_fails_initialisation_with_its_message() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("bad");
    let bad = dir.join("broken.rhai");
    std::fs::write(&bad, "let t = task(\"x\");\nt.object = sphere(-2.0, 0.1);\nt").unwrap();
    let c = fmu.instantiate("b", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.set_string(c, 0, bad.to_str().unwrap()), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Error);
    assert!(logged("broken.rhai:2:") && logged("mass must be > 0"), "{:?}", LOG.lock().unwrap());
    fmu.free(c);
}

#[test]
fn fmu_state_round_trips_including_serialisation() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("state");
    let c = fmu.instantiate("s", &layout.guid, &format!("file:{}", dir.display().to_string().replace(' ', "%20")));
    assert!(!c.is_null(), "file:/ form");
    // Every parameter travels in the state: the scales too.
    let r = layout.reals();
    assert_eq!(fmu.set_real(c, r.velocity_scale, 0.5), Status::Ok);
    assert_eq!(fmu.set_real(c, r.acceleration_scale, 0.75), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    assert_eq!(fmu.step(c, 0.0, 0.1), Status::Ok);
    let outs = all_outputs(&layout);
    let mut st: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.get_state(c, &mut st), Status::Ok);
    let at_01 = fmu.get_real(c, &outs).1;
    assert_eq!(fmu.step(c, 0.1, 0.05), Status::Ok);
    let at_015 = fmu.get_real(c, &outs).1;
    assert_eq!(fmu.set_state(c, st), Status::Ok);
    assert_eq!(fmu.get_real(c, &outs).1, at_01);
    assert_eq!(fmu.step(c, 0.1, 0.05), Status::Ok);
    assert_eq!(fmu.get_real(c, &outs).1, at_015);
    // Serialised into a fresh instance.
    let buf = fmu.serialize(c, st);
    let c2 = fmu.instantiate("s2", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.init(c2, 0.0), Status::Ok);
    let mut st2: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.deserialize(c2, &buf, &mut st2), Status::Ok);
    assert_eq!(fmu.set_state(c2, st2), Status::Ok);
    assert_eq!(fmu.get_real(c2, &outs).1, at_01);
    assert_eq!(fmu.get_real(c2, &[r.velocity_scale, r.acceleration_scale]).1, vec![0.5, 0.75]);
    assert_eq!(fmu.deserialize(c2, &buf[..buf.len() - 1], &mut st2), Status::Error);
    assert_eq!(fmu.free_state(c, &mut st), Status::Ok);
    assert!(st.is_null());
    let mut gone = st2;
    assert_eq!(fmu.free_state(c2, &mut gone), Status::Ok);
    assert_eq!(fmu.set_state(c2, st2), Status::Error); // freed state is refused
    fmu.free(c2);
    fmu.free(c);
}

#[test]
fn instances_in_threads_match_a_sequential_run() {
    // 16 instances stepped from 8 threads (two each, interleaved, with their own
    // step sizes and torque scales) give exactly the outputs of a sequential run.
    let fmu = Fmu::load();
    let (dir, layout) = resources("threads");
    let uri = file_uri(&dir);
    let outs = all_outputs(&layout);
    let run_pair = |fmu: &Fmu, pair: usize| -> Vec<Vec<f64>> {
        let seeds = [2 * pair, 2 * pair + 1];
        let cs: Vec<_> = seeds
            .iter()
            .map(|&seed| {
                let c = fmu.instantiate(&format!("t{seed}"), &layout.guid, &uri);
                assert_eq!(fmu.set_real(c, layout.vr_torque_scale(), 0.7 + 0.1 * (seed % 4) as f64), Status::Ok);
                assert_eq!(fmu.init(c, 0.0), Status::Ok);
                c
            })
            .collect();
        let mut t = [0.0; 2];
        let mut out = vec![Vec::new(), Vec::new()];
        for k in 0..120 {
            for (i, &c) in cs.iter().enumerate() {
                let h = 0.001 + 0.001 * ((k + seeds[i]) % 3) as f64;
                assert_eq!(fmu.step(c, t[i], h), Status::Ok);
                t[i] += h;
                out[i].extend(fmu.get_real(c, &outs).1);
            }
        }
        cs.into_iter().for_each(|c| fmu.free(c));
        out
    };
    let seq: Vec<Vec<f64>> = (0..8).flat_map(|p| run_pair(&fmu, p)).collect();
    let par: Vec<Vec<f64>> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..8)
            .map(|p| {
                let (f, r) = (&fmu, &run_pair);
                sc.spawn(move || r(f, p))
            })
            .collect();
        hs.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(seq.len(), 16);
    assert_eq!(seq, par);
}

/// Resident memory of this process [bytes] (Linux).
fn rss() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    statm.split_whitespace().nth(1).unwrap().parse::<usize>().unwrap() * 4096
}

#[test]
fn ten_thousand_instances_keep_memory_flat() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("many");
    let uri = file_uri(&dir);
    let cycle = |k: usize| {
        let c = fmu.instantiate(&format!("m{k}"), &layout.guid, &uri);
        assert!(!c.is_null());
        // Every 500th instance also plans and steps (the plan is the big allocation).
        if k.is_multiple_of(500) {
            assert_eq!(fmu.init(c, 0.0), Status::Ok);
            assert_eq!(fmu.step(c, 0.0, 0.01), Status::Ok);
        }
        fmu.free(c);
    };
    (0..1000).for_each(cycle);
    let before = rss();
    (1000..11_000).for_each(cycle);
    let after = rss();
    eprintln!(
        "RSS after 1 000 instances {:.1} MiB, after 10 000 more {:.1} MiB",
        before as f64 / 1048576.0,
        after as f64 / 1048576.0
    );
    assert!(after < before + 4 * 1024 * 1024, "memory grew by {} KiB over 10 000 instances", (after - before) / 1024);
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Instantiated,
    Initialization,
    StepComplete,
    Terminated,
}

#[test]
fn every_function_in_every_wrong_state() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("states");
    let uri = file_uri(&dir);
    use State::*;
    let to = |s: State| -> Component {
        let c = fmu.instantiate("st", &layout.guid, &uri);
        if s != Instantiated {
            assert_eq!(fmu.setup(c, 0.0), Status::Ok);
            assert_eq!(fmu.status0("fmi2EnterInitializationMode", c), Status::Ok);
        }
        if matches!(s, StepComplete | Terminated) {
            assert_eq!(fmu.status0("fmi2ExitInitializationMode", c), Status::Ok);
        }
        if s == Terminated {
            assert_eq!(fmu.status0("fmi2Terminate", c), Status::Ok);
        }
        c
    };
    // (function, the states it is allowed in), per the FMI 2.0 co-simulation state machine.
    type Call<'a> = Box<dyn Fn(Component) -> Status + 'a>;
    let calls: Vec<(&str, Vec<State>, Call)> = vec![
        ("fmi2SetupExperiment", vec![Instantiated], Box::new(|c| fmu.setup(c, 0.0))),
        (
            "fmi2EnterInitializationMode",
            vec![Instantiated],
            Box::new(|c| fmu.status0("fmi2EnterInitializationMode", c)),
        ),
        (
            "fmi2ExitInitializationMode",
            vec![Initialization],
            Box::new(|c| fmu.status0("fmi2ExitInitializationMode", c)),
        ),
        ("fmi2DoStep", vec![StepComplete], Box::new(|c| fmu.step(c, 0.0, 0.001))),
        ("fmi2Terminate", vec![Initialization, StepComplete], Box::new(|c| fmu.status0("fmi2Terminate", c))),
        (
            "setting the fixed parameter 'torqueScale'",
            vec![Instantiated, Initialization],
            Box::new(|c| fmu.set_real(c, layout.vr_torque_scale(), 0.9)),
        ),
        ("fmi2GetReal", vec![Initialization, StepComplete, Terminated], Box::new(|c| fmu.get_real(c, &[0]).0)),
        (
            "fmi2Reset",
            vec![Instantiated, Initialization, StepComplete, Terminated],
            Box::new(|c| fmu.status0("fmi2Reset", c)),
        ),
    ];
    let mut checked = 0;
    for state in [Instantiated, Initialization, StepComplete, Terminated] {
        for (name, allowed, call) in &calls {
            let c = to(state);
            LOG.lock().unwrap().clear();
            let st = call(c);
            if allowed.contains(&state) {
                assert_eq!(st, Status::Ok, "{name} in {state:?}: {:?}", LOG.lock().unwrap());
            } else {
                assert_eq!(st, Status::Error, "{name} must be refused in {state:?}");
                let logs = LOG.lock().unwrap().join("\n");
                assert!(
                    logs.contains("not allowed in state")
                        || logs.contains("outputs are available from initialisation mode on"),
                    "{name} in {state:?}: {logs}"
                );
                checked += 1;
            }
            fmu.free(c);
        }
    }
    assert_eq!(checked, 17, "wrong-state calls checked");
}

#[test]
fn fmi_rows_of_the_catalogue_hold() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/bad-input.md")).unwrap();
    let rows: Vec<(String, Option<String>)> = doc
        .lines()
        .filter(|l| l.starts_with("| `fmi-"))
        .map(|l| {
            let cells: Vec<&str> = l.split(" | ").collect();
            let id = cells[0].trim_start_matches("| ").trim_matches('`').to_string();
            let last = cells.last().unwrap().trim_end_matches(" |");
            (id, last.split('`').nth(1).map(str::to_string))
        })
        .collect();
    let fmu = Fmu::load();
    let (dir, layout) = resources("catalogue");
    let uri = file_uri(&dir);
    let inst: Symbol<
        unsafe extern "C" fn(
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const CallbackFunctions,
            c_int,
            c_int,
        ) -> Component,
    > = fmu.sym("fmi2Instantiate");
    let cb = callbacks();
    let (name, guid, curi) =
        (CString::new("cat").unwrap(), CString::new(layout.guid.clone()).unwrap(), CString::new(uri.clone()).unwrap());
    for (id, frag) in &rows {
        LOG.lock().unwrap().clear();
        let mut status = Status::Error;
        match id.as_str() {
            "fmi-wrong-guid" => assert!(fmu.instantiate("g", "{00000000-0000-0000-0000-000000000000}", &uri).is_null()),
            "fmi-model-exchange" => {
                assert!(unsafe { inst(name.as_ptr(), 0, guid.as_ptr(), curi.as_ptr(), &cb, 0, 0) }.is_null())
            }
            "fmi-null-callbacks" => assert!(
                unsafe { inst(name.as_ptr(), 1, guid.as_ptr(), curi.as_ptr(), std::ptr::null(), 0, 0) }.is_null()
            ),
            "fmi-bad-resources" => {
                assert!(fmu.instantiate("r", &layout.guid, "file:///nonexistent/resources").is_null())
            }
            "fmi-wrong-state" => {
                let c = fmu.instantiate("w", &layout.guid, &uri);
                status = fmu.step(c, 0.0, 0.001);
                fmu.free(c);
            }
            "fmi-unknown-vr" | "fmi-set-output" | "fmi-null-array" | "fmi-time-gap" | "fmi-negative-step" => {
                let c = fmu.instantiate("v", &layout.guid, &uri);
                assert_eq!(fmu.init(c, 0.0), Status::Ok);
                status = match id.as_str() {
                    "fmi-unknown-vr" => fmu.get_real(c, &[9999]).0,
                    "fmi-set-output" => fmu.set_real(c, 0, 0.5),
                    "fmi-null-array" => {
                        let f: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status> =
                            fmu.sym("fmi2GetReal");
                        unsafe { f(c, [0 as Vr].as_ptr(), 1, std::ptr::null_mut()) }
                    }
                    "fmi-time-gap" => fmu.step(c, 0.5, 0.001),
                    _ => fmu.step(c, 0.0, -0.001),
                };
                fmu.free(c);
            }
            "fmi-bad-param" => {
                let c = fmu.instantiate("p", &layout.guid, &uri);
                status = fmu.set_real(c, layout.vr_torque_scale(), -1.0);
                fmu.free(c);
            }
            "fmi-bad-scale" => {
                let c = fmu.instantiate("q", &layout.guid, &uri);
                status = fmu.set_real(c, layout.reals().velocity_scale, f64::NAN);
                assert_eq!(fmu.set_real(c, layout.reals().acceleration_scale, 0.0), Status::Error);
                fmu.free(c);
            }
            "fmi-bad-script-param" => {
                let c = fmu.instantiate("p", &layout.guid, &uri);
                status = fmu.set_real(c, layout.param_vr(0).1, f64::NAN);
                fmu.free(c);
            }
            "fmi-bad-solver" => {
                let c = fmu.instantiate("s", &layout.guid, &uri);
                status = fmu.set_string(c, cotopp_fmi::variables::vr::SOLVER, "simplex");
                fmu.free(c);
            }
            "fmi-bad-script" => {
                std::fs::write(dir.join("broken.rhai"), "let t = task(\"x\"\n").unwrap();
                let c = fmu.instantiate("b", &layout.guid, &uri);
                assert_eq!(fmu.set_string(c, 0, "broken.rhai"), Status::Ok);
                assert_eq!(fmu.setup(c, 0.0), Status::Ok);
                assert_eq!(fmu.status0("fmi2EnterInitializationMode", c), Status::Ok);
                status = fmu.status0("fmi2ExitInitializationMode", c);
                fmu.free(c);
            }
            "fmi-foreign-pointer" => {
                let c = fmu.instantiate("f", &layout.guid, &uri);
                fmu.free(c);
                for p in [c, 0x1234 as Component, std::ptr::null_mut()] {
                    assert_eq!(fmu.step(p, 0.0, 0.001), Status::Error);
                    assert_eq!(fmu.get_real(p, &[0]).0, Status::Error);
                    fmu.free(p);
                }
            }
            "fmi-bad-state-bytes" => {
                let c = fmu.instantiate("d", &layout.guid, &uri);
                let mut st = std::ptr::null_mut();
                status = fmu.deserialize(c, &[0x41 as c_char; 20], &mut st);
                assert!(st.is_null());
                fmu.free(c);
            }
            other => panic!("docs/bad-input.md row `{other}` has no case here"),
        }
        assert_eq!(status, Status::Error, "{id}");
        if let Some(frag) = frag {
            let logs = LOG.lock().unwrap().join("\n");
            assert!(logs.contains(frag.as_str()), "row `{id}`: the log says\n{logs}\nbut the table promises\n  {frag}");
        }
    }
    assert!(rows.len() >= 15, "{} FMI rows", rows.len());
}

#[test]
fn freeing_an_instance_frees_the_states_it_made() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("states-free");
    let uri = file_uri(&dir);
    let cycle = |k: usize| -> *mut c_void {
        let c = fmu.instantiate(&format!("s{k}"), &layout.guid, &uri);
        assert_eq!(fmu.init(c, 0.0), Status::Ok);
        let mut st = std::ptr::null_mut();
        assert_eq!(fmu.get_state(c, &mut st), Status::Ok);
        // The master forgets fmi2FreeFMUstate; fmi2FreeInstance must release it.
        fmu.free(c);
        st
    };
    let stale = cycle(0);
    (1..40).for_each(|k| {
        cycle(k);
    });
    let before = rss();
    (40..240).for_each(|k| {
        cycle(k);
    });
    let after = rss();
    assert!(
        after < before + 4 * 1024 * 1024,
        "memory grew by {} KiB over 200 forgotten states",
        (after - before) / 1024
    );
    // A state freed with its instance is refused, not dereferenced.
    let c = fmu.instantiate("late", &layout.guid, &uri);
    assert_eq!(fmu.set_state(c, stale), Status::Error);
    assert!(logged("not an FMU state of this FMU"));
    fmu.free(c);
}

#[test]
fn reset_states_task_names_and_grid_are_safe_for_the_host() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("host");
    let n = layout.real_outputs() as Vr; // the `duration` value reference
    let c = fmu.instantiate("h", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let t = fmu.get_real(c, &[n]).1[0];
    assert!((t - 0.2692934).abs() < 1e-6, "{t}");
    // Reset, initialise again with the same parameters: the same duration.
    assert_eq!(fmu.status0("fmi2Reset", c), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    assert_eq!(fmu.get_real(c, &[n]).1[0], t);
    let other = fmu.instantiate("h2", &layout.guid, &file_uri(&dir));
    // Task names outside resources/ or not scripts are refused before reading them.
    for bad in ["../../../../etc/passwd", "../outside.rhai", "/etc/passwd"] {
        assert_eq!(fmu.set_string(other, 0, bad), Status::Error, "{bad}");
    }
    assert_eq!(fmu.set_integer(other, 0, 10_000_000), Status::Error);
    // States: one instance's state is refused by another; junk with time NaN is refused.
    let mut st: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.get_state(c, &mut st), Status::Ok);
    assert_eq!(fmu.set_state(other, st), Status::Error);
    assert!(logged("belongs to another instance"));
    let buf = fmu.serialize(c, st);
    let mut bad = buf.clone();
    for (k, b) in f64::NAN.to_le_bytes().iter().enumerate() {
        bad[36 + k] = *b as c_char;
    }
    let mut st2: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.deserialize(c, &bad, &mut st2), Status::Error);
    // A state whose task cannot be planned is refused whole: the instance keeps
    // stepping its own plan from its own time.
    assert_eq!(fmu.step(c, 0.0, 0.05), Status::Ok);
    let before = fmu.get_real(c, &[0]).1;
    let mut other_task = buf;
    let tail = other_task.len() - 1;
    other_task[tail] = b'x' as c_char; // "paper1989.rhax"
    assert_eq!(fmu.deserialize(c, &other_task, &mut st2), Status::Ok);
    assert_eq!(fmu.set_state(c, st2), Status::Error);
    assert_eq!(fmu.get_real(c, &[0]).1, before);
    assert_eq!(fmu.step(c, 0.05, 0.05), Status::Ok);
    fmu.free(other);
    fmu.free(c);
}

#[test]
fn planning_in_one_instance_does_not_hold_up_another() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let fmu = Fmu::load();
    let (dir, layout) = resources("block");
    let uri = file_uri(&dir);
    let planning_done = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            let c = fmu.instantiate("slow", &layout.guid, &uri);
            assert_eq!(fmu.set_integer(c, 0, 300_000), Status::Ok);
            assert_eq!(fmu.init(c, 0.0), Status::Ok);
            planning_done.store(true, Ordering::SeqCst);
            fmu.free(c);
        });
        std::thread::sleep(std::time::Duration::from_millis(50));
        // Meanwhile: instantiate, plan, step and free others.
        let clock = std::time::Instant::now();
        for k in 0..4 {
            let c = fmu.instantiate(&format!("fast{k}"), &layout.guid, &uri);
            assert_eq!(fmu.init(c, 0.0), Status::Ok);
            for i in 0..10 {
                assert_eq!(fmu.step(c, i as f64 * 0.01, 0.01), Status::Ok);
            }
            fmu.free(c);
        }
        let others = clock.elapsed();
        let still_planning = !planning_done.load(Ordering::SeqCst);
        eprintln!(
            "4 other instances: {:.1} ms, the slow plan still running: {still_planning}",
            others.as_secs_f64() * 1e3
        );
        assert!(
            still_planning,
            "the other instances finished only after the slow plan ({others:?}): they were held up"
        );
    });
}

/// What the re-entering logger below calls back into, through the component
/// environment the master passes at instantiation.
struct Reentry {
    lib: Library,
    guid: CString,
    uri: CString,
    target: std::sync::atomic::AtomicPtr<c_void>,
    /// Statuses of the calls the logger made: (fmi2GetReal on the instance, fmi2Instantiate of another).
    seen: Mutex<Vec<(Status, bool)>>,
}

/// A logger that, while the FMU is logging an error of `target`, calls into the FMU
/// again: fmi2GetReal on the same instance, fmi2Instantiate (and frees that one),
/// then fmi2FreeInstance of the instance whose call is still running.
extern "C" fn reentering_logger(
    env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _cat: *const c_char,
    _fmt: *const c_char,
    _msg: *const c_char,
) {
    let r = unsafe { &*(env as *const Reentry) };
    let c = r.target.swap(std::ptr::null_mut(), std::sync::atomic::Ordering::SeqCst);
    if c.is_null() {
        return;
    }
    unsafe {
        let get: Symbol<unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> Status> =
            r.lib.get(b"fmi2GetReal").unwrap();
        let mut v = 0.0;
        let same = get(c as Component, &0, 1, &mut v);
        let inst: Symbol<
            unsafe extern "C" fn(
                *const c_char,
                c_int,
                *const c_char,
                *const c_char,
                *const CallbackFunctions,
                c_int,
                c_int,
            ) -> Component,
        > = r.lib.get(b"fmi2Instantiate").unwrap();
        let cb = callbacks();
        let other = inst(c"re".as_ptr(), 1, r.guid.as_ptr(), r.uri.as_ptr(), &cb, 0, 0);
        let free: Symbol<unsafe extern "C" fn(Component)> = r.lib.get(b"fmi2FreeInstance").unwrap();
        free(other);
        r.seen.lock().unwrap().push((same, !other.is_null()));
        free(c as Component);
    }
}

#[test]
fn a_logger_that_calls_back_into_the_fmu_neither_deadlocks_nor_crashes() {
    let fmu = Fmu::load();
    let (dir, layout) = resources("reenter");
    let r = Box::new(Reentry {
        lib: unsafe { Library::new(library_path()).unwrap() },
        guid: CString::new(layout.guid.clone()).unwrap(),
        uri: CString::new(file_uri(&dir)).unwrap(),
        target: std::sync::atomic::AtomicPtr::new(std::ptr::null_mut()),
        seen: Mutex::new(Vec::new()),
    });
    let cb = CallbackFunctions {
        // SAFETY: as for `logger`.
        logger: Some(unsafe { std::mem::transmute::<*const (), VariadicLogger>(reentering_logger as *const ()) }),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: &*r as *const Reentry as *mut c_void,
    };
    let inst: Symbol<
        unsafe extern "C" fn(
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const CallbackFunctions,
            c_int,
            c_int,
        ) -> Component,
    > = fmu.sym("fmi2Instantiate");
    let c = unsafe { inst(c"host".as_ptr(), 1, r.guid.as_ptr(), r.uri.as_ptr(), &cb, 0, 0) };
    assert!(!c.is_null());
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    r.target.store(c, std::sync::atomic::Ordering::SeqCst);
    // An unknown value reference: the FMU logs an error, and the logger calls back.
    assert_eq!(fmu.get_real(c, &[9999]).0, Status::Error);
    let seen = r.seen.lock().unwrap().clone();
    assert_eq!(seen, vec![(Status::Error, true)], "re-entry on the same instance refused, another instance made");
    // The logger freed the instance mid-call: it is gone now, and refused.
    assert_eq!(fmu.step(c, 0.0, 0.01), Status::Error);
}

#[test]
fn script_parameters_are_fmu_parameters_and_travel_in_the_state() {
    use cotopp_fmi::variables::Kind;
    let fmu = Fmu::load();
    let (dir, layout) = resources("script-params");
    // The reference script reads mass and base_y: Real parameters after accelerationScale.
    let names: Vec<&str> = layout.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["mass", "base_y"]);
    let (kind, mass) = layout.param_vr(0);
    assert_eq!((kind, mass), (Kind::Real, layout.reals().acceleration_scale + 1));
    let c = fmu.instantiate("p", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.get_real(c, &[mass]).1, vec![1.0], "the script's default");
    assert_eq!(fmu.set_real(c, mass, f64::NAN), Status::Error);
    assert!(logged("params.mass must be finite, got NaN"));
    assert_eq!(fmu.set_real(c, mass, 2.5), Status::Ok);
    assert_eq!(fmu.init(c, 0.0), Status::Ok);
    let (_, d) = fmu.get_real(c, &[layout.vr_duration()]);
    // The same as loading the script with mass = 2.5 and planning it here.
    let load = cotopp_script::LoadOptions {
        params: [("mass".to_string(), cotopp_script::params::Value::Number(2.5))].into(),
        ..Default::default()
    };
    let task = cotopp_script::load_with(&dir.join("paper1989.rhai"), &load).unwrap().task;
    let p = cotopp::plan::plan(&task, &Default::default()).unwrap();
    assert_eq!(d[0], p.duration());
    assert!(d[0] > 0.2693, "heavier than the reference's 1 kg: {}", d[0]);
    assert_eq!(fmu.set_real(c, mass, 3.0), Status::Error, "fixed once initialised");
    // Serialised and restored into an instance that has the default mass.
    let mut st: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.get_state(c, &mut st), Status::Ok);
    let buf = fmu.serialize(c, st);
    let c2 = fmu.instantiate("p2", &layout.guid, &file_uri(&dir));
    assert_eq!(fmu.init(c2, 0.0), Status::Ok);
    let mut st2: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.deserialize(c2, &buf, &mut st2), Status::Ok);
    assert_eq!(fmu.set_state(c2, st2), Status::Ok);
    assert_eq!(fmu.get_real(c2, &[mass, layout.vr_duration()]).1, vec![2.5, d[0]]);
    // A state with a parameter too many is refused.
    let mut longer = buf.clone();
    longer.extend(1.0f64.to_le_bytes().map(|b| b as c_char));
    let mut st3: *mut c_void = std::ptr::null_mut();
    assert_eq!(fmu.deserialize(c2, &longer, &mut st3), Status::Ok);
    assert_eq!(fmu.set_state(c2, st3), Status::Error);
    assert!(logged("it has 3 script parameters, this FMU 2"));
    for s in [&mut st, &mut st2, &mut st3] {
        let _ = fmu.free_state(c2, s);
    }
    fmu.free(c2);
    fmu.free(c);
}
