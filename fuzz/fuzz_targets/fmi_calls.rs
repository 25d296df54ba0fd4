//! Random sequences of FMI 2.0 calls through the FMU's C ABI, with valid and invalid
//! arguments in every state: statuses come back, the process never goes down.
#![no_main]

use cotopp_fmu::ffi::*;
use cotopp_fmu::types::*;
use libfuzzer_sys::fuzz_target;
use std::ffi::{CString, c_char, c_void};
use std::sync::OnceLock;

/// An unpacked FMU folder with the reference task (made once per process).
fn resources() -> &'static (CString, CString) {
    static R: OnceLock<(CString, CString)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("cotopp-fuzz-{}", std::process::id()));
        let layout = cotopp_fmi::package::write_reference_resources(&dir).unwrap();
        (CString::new(layout.guid).unwrap(), CString::new(format!("file://{}", dir.display())).unwrap())
    })
}

fuzz_target!(|data: &[u8]| {
    let (guid, uri) = resources();
    let cb = CallbackFunctions { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
    let mut comps: Vec<Component> = Vec::new();
    let mut states: Vec<FmuState> = Vec::new();
    let mut bytes = data.iter().copied();
    let mut byte = move || bytes.next();
    let name = c"fuzz";
    let strings = [c"phase-plane", c"reachability", c"optimal", c"min-norm", c"", c"paper1989.rhai", c"/nonexistent.rhai", c"bogus"];
    let reals = [0.0, 1e-3, 0.01, 0.5, 1.0, -1.0, f64::NAN, f64::INFINITY, 1e300, -0.0];
    while let Some(op) = byte() {
        let arg = byte().unwrap_or(0) as usize;
        // A component: one of ours, a freed one, NULL or garbage.
        let comp = |comps: &Vec<Component>| -> Component {
            match arg % 8 {
                6 => std::ptr::null_mut(),
                7 => 0x1234 as *mut c_void,
                i => comps.get(i % comps.len().max(1)).copied().unwrap_or(std::ptr::null_mut()),
            }
        };
        let c = comp(&comps);
        let vr = [(arg % 64) as ValueReference, (arg / 3 % 64) as ValueReference];
        let r = reals[arg % reals.len()];
        unsafe {
            match op % 20 {
                0 if comps.len() < 4 => {
                    let g = if arg % 5 == 0 { c"{wrong}".as_ptr() } else { guid.as_ptr() };
                    let kind = if arg % 7 == 0 { MODEL_EXCHANGE } else { CO_SIMULATION };
                    let cbp = if arg % 11 == 0 { std::ptr::null() } else { &cb as *const _ };
                    let p = fmi2Instantiate(name.as_ptr(), kind, g, uri.as_ptr(), cbp, 0, (arg % 2) as Boolean);
                    if !p.is_null() {
                        comps.push(p);
                    }
                }
                1 => {
                    fmi2SetupExperiment(c, (arg % 2) as Boolean, 1e-6, r, (arg % 3 == 0) as Boolean, r + 1.0);
                }
                2 => {
                    fmi2EnterInitializationMode(c);
                }
                3 => {
                    fmi2ExitInitializationMode(c);
                }
                4 => {
                    fmi2DoStep(c, r, reals[(arg / 7) % reals.len()], 1);
                }
                5 => {
                    let mut out = [0.0; 2];
                    fmi2GetReal(c, vr.as_ptr(), 2, out.as_mut_ptr());
                    fmi2GetReal(c, std::ptr::null(), 1, out.as_mut_ptr());
                }
                6 => {
                    fmi2SetReal(c, vr.as_ptr(), 1, [r].as_ptr());
                }
                7 => {
                    let mut v = [0 as Integer; 1];
                    fmi2GetInteger(c, vr.as_ptr(), 1, v.as_mut_ptr());
                    fmi2SetInteger(c, vr.as_ptr(), 1, [(arg as Integer) * 37 - 100].as_ptr());
                }
                8 => {
                    let mut v = [0 as Boolean; 1];
                    fmi2GetBoolean(c, vr.as_ptr(), 1, v.as_mut_ptr());
                    fmi2SetBoolean(c, vr.as_ptr(), 1, [1].as_ptr());
                }
                9 => {
                    let mut v: [*const c_char; 1] = [std::ptr::null()];
                    fmi2GetString(c, vr.as_ptr(), 1, v.as_mut_ptr());
                    let s = strings[arg % strings.len()].as_ptr();
                    fmi2SetString(c, vr.as_ptr(), 1, [s].as_ptr());
                }
                10 => {
                    fmi2Terminate(c);
                }
                11 => {
                    fmi2Reset(c);
                }
                12 if !comps.is_empty() => {
                    let i = arg % comps.len();
                    fmi2FreeInstance(comps.swap_remove(i));
                }
                13 => {
                    let mut st: FmuState = std::ptr::null_mut();
                    if fmi2GetFMUstate(c, &mut st) == Status::Ok && !st.is_null() {
                        states.push(st);
                    }
                }
                14 if !states.is_empty() => {
                    fmi2SetFMUstate(c, states[arg % states.len()]);
                }
                15 if !states.is_empty() => {
                    let i = arg % states.len();
                    let mut st = states.swap_remove(i);
                    fmi2FreeFMUstate(c, &mut st);
                }
                16 if !states.is_empty() => {
                    let st = states[arg % states.len()];
                    let mut size = 0usize;
                    if fmi2SerializedFMUstateSize(c, st, &mut size) == Status::Ok && size < 1 << 20 {
                        let mut buf = vec![0 as Byte; size];
                        fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), size);
                        // Damage it sometimes.
                        if arg % 3 == 0 && !buf.is_empty() {
                            let j = arg % buf.len();
                            buf[j] = buf[j].wrapping_add(1);
                        }
                        let mut back: FmuState = std::ptr::null_mut();
                        if fmi2DeSerializeFMUstate(c, buf.as_ptr(), buf.len(), &mut back) == Status::Ok && !back.is_null() {
                            states.push(back);
                        }
                    }
                }
                17 => {
                    let junk = [0x41 as Byte; 16];
                    let mut back: FmuState = std::ptr::null_mut();
                    fmi2DeSerializeFMUstate(c, junk.as_ptr(), junk.len(), &mut back);
                    if !back.is_null() {
                        states.push(back);
                    }
                }
                18 => {
                    let mut st = Status::Ok;
                    fmi2GetStatus(c, DO_STEP_STATUS, &mut st);
                    let mut t = 0.0;
                    fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, &mut t);
                    fmi2CancelStep(c);
                }
                _ => {
                    fmi2SetDebugLogging(c, (arg % 2) as Boolean, 0, std::ptr::null());
                }
            }
        }
    }
    unsafe {
        for mut st in states {
            let c = comps.first().copied().unwrap_or(std::ptr::null_mut());
            fmi2FreeFMUstate(c, &mut st);
        }
    }
    for c in comps {
        fmi2FreeInstance(c);
    }
});
