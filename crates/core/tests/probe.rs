mod common;
use common::paths::random_path;
use common::rng::Rng;
use cotopp::plan::{PlanOptions, plan};
use cotopp::task::path::FnPath;
use cotopp::task::reference::paper1989;
use std::sync::Arc;

#[test]
fn probe() {
    let k: usize = std::env::var("K").unwrap().parse().unwrap();
    let s0: f64 = std::env::var("S").unwrap().parse().unwrap();
    let mut rng = Rng(0x5EED_C0707);
    let mut task = paper1989();
    for _ in 0..k {
        let _ = random_path(&mut rng);
    }
    task.path = Arc::new(FnPath(random_path(&mut rng)));
    let p = plan(
        &task,
        &PlanOptions { grid: std::env::var("N").map(|v| v.parse().unwrap()).unwrap_or(1000), ..Default::default() },
    )
    .unwrap();
    eprintln!("fallback {:?}", p.fallback);
    let c = &p.dynamics.constraints;
    eprintln!("nodes {}", c.nodes());
    for (i, &s) in c.s.iter().enumerate().filter(|(_, s)| (**s - s0).abs() < 0.004) {
        eprintln!("node {i} s={s}");
    }
    let pr = cotopp::topp::solve(c, 0.0, 0.0, &Default::default()).unwrap();
    eprintln!("pp switches {:?}", pr.switches);
    for kn in pr.knots.iter().filter(|k| (k.s - s0).abs() < 0.003) {
        eprintln!("knot {kn:?}");
    }
}
