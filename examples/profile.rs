fn main() {
    let task = cotopp::task::reference::paper1989();
    let pd = task.sample(1000, 1.0).unwrap();
    let what = std::env::args().nth(1).unwrap_or_default();
    for _ in 0..200 {
        if what == "coef" { std::hint::black_box(task.sample(1000, 1.0).unwrap()); }
        else { let p = cotopp::topp::solve(&pd.constraints, 0.0, 0.0, &Default::default()).unwrap(); std::hint::black_box(cotopp::topp::Trajectory::from_profile(&p).unwrap()); }
    }
}
