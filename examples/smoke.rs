fn main() {
    let task = cotopp::task::reference::paper1989();
    for n in [100, 250, 500, 1000, 2000, 4000] {
        let t0 = std::time::Instant::now();
        let r = cotopp::plan::plan(&task, &cotopp::plan::PlanOptions { grid: n, ..Default::default() });
        match r {
            Ok(p) => println!("N={n} T={:.10} switches={:?} {:?}", p.duration(), p.switches(), t0.elapsed()),
            Err(e) => println!("N={n} error: {e}"),
        }
    }
}
