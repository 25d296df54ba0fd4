fn main() {
    let t0 = std::time::Instant::now();
    let task = match cotopp::script::load(std::path::Path::new("scripts/paper1989.rhai")) { Ok(t) => t, Err(e) => { println!("{e}"); return; } };
    println!("load {:?}", t0.elapsed());
    let t1 = std::time::Instant::now();
    let pd = task.sample(1000, 1.0).unwrap();
    println!("sample {:?}", t1.elapsed());
    let a = cotopp::plan::plan(&task, &Default::default()).unwrap();
    let b = cotopp::plan::plan(&cotopp::task::reference::paper1989(), &Default::default()).unwrap();
    println!("{} {} {:e}", a.duration(), b.duration(), a.duration() - b.duration());
    let _ = pd;
}
