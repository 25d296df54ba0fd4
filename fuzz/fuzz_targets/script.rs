//! Task scripts: any text loads or fails with an error; a task that loads plans or
//! fails with an error. Never a panic, never NaN in a plan, and every plan passes
//! its own final audit again.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let Ok(task) = cotopp_script::load_str(src, "fuzz.rhai", None) else { return };
    let opt = cotopp::plan::PlanOptions { grid: 24, ..Default::default() };
    if let Ok(p) = cotopp::plan::plan(&task, &opt) {
        let mut out = vec![0.0; p.layout().len()];
        for k in 0..=8 {
            p.write_outputs(p.duration() * k as f64 / 8.0, &mut out);
            assert!(out.iter().all(|v| v.is_finite()), "NaN in a plan");
        }
        p.audit().expect("a reported plan passes its audit");
    }
});
