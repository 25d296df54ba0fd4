//! FMU speed: fmi2DoStep plus reading every output, and instantiation to the first
//! step of the reference task. Calls the exported functions in-process.
//! `cargo bench -p cotopp-fmu`.

use cotopp_fmu::ffi::*;
use cotopp_fmu::types::{CallbackFunctions, Component};
use criterion::{Criterion, criterion_group, criterion_main};
use std::ffi::CString;
use std::hint::black_box;

fn setup() -> (CString, CString, cotopp_fmi::variables::Layout) {
    let dir = std::env::temp_dir().join(format!("cotopp-bench-{}", std::process::id()));
    let layout = cotopp_fmi::package::write_reference_resources(&dir).unwrap();
    (CString::new(layout.guid.clone()).unwrap(), CString::new(format!("file://{}", dir.display())).unwrap(), layout)
}

fn start(guid: &CString, uri: &CString) -> Component {
    let cb = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    unsafe {
        let c = fmi2Instantiate(c"bench".as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0);
        fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        c
    }
}

fn bench(cr: &mut Criterion) {
    let (guid, uri, layout) = setup();
    let c = start(&guid, &uri);
    let vrs: Vec<u32> = (0..layout.real_outputs() as u32).collect();
    let mut out = vec![0.0; vrs.len()];
    let mut t = 0.0;
    cr.bench_function("fmi2DoStep + fmi2GetReal(all outputs)", |b| {
        b.iter(|| unsafe {
            // Cycle through the motion so every part of the plan is sampled.
            if t > 0.27 {
                fmi2Reset(c);
                fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
                fmi2EnterInitializationMode(c);
                fmi2ExitInitializationMode(c);
                t = 0.0;
            }
            fmi2DoStep(c, t, 1e-4, 1);
            t += 1e-4;
            fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
            black_box(&out);
        })
    });
    fmi2FreeInstance(c);
    let mut g = cr.benchmark_group("startup");
    g.sample_size(20);
    g.bench_function("instantiate → first step (reference task)", |b| {
        b.iter(|| {
            let c = start(&guid, &uri);
            fmi2DoStep(c, 0.0, 1e-3, 1);
            fmi2FreeInstance(c);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
