//! Planning the reference task at N = 100, 1 000 and 10 000, split into the
//! coefficient computation (IK, Newton–Euler, load split along the path) and the
//! phase-plane solve (with timing); the reachability solver with min-norm and optimal
//! load sharing at N = 1 000; every shipped script, with and without friction and
//! optimal sharing, at N = 1 000 and 12 000 (growth with N: no cliff).
//! `cargo bench --bench plan` (`-- scaling` for the last alone).

#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

use cotopp::task::reference::paper1989;
use cotopp::topp::{self, Trajectory};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let task = paper1989();
    let mut g = c.benchmark_group("reference");
    g.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    for n in [100usize, 1_000, 10_000] {
        g.bench_with_input(BenchmarkId::new("coefficients", n), &n, |b, &n| {
            b.iter(|| black_box(task.sample(n, 1.0).unwrap()))
        });
        let pd = task.sample(n, 1.0).unwrap();
        g.bench_with_input(BenchmarkId::new("solve", n), &n, |b, _| {
            b.iter(|| {
                let p = topp::solve(&pd.constraints, 0.0, 0.0, &Default::default()).unwrap();
                black_box(Trajectory::from_profile(&p).unwrap())
            })
        });
        g.bench_with_input(BenchmarkId::new("total", n), &n, |b, &n| {
            b.iter(|| {
                black_box(
                    cotopp::plan::plan(&task, &cotopp::plan::PlanOptions { grid: n, ..Default::default() }).unwrap(),
                )
            })
        });
    }
    g.finish();
}

/// The script's share: the reference task from `scripts/paper1989.rhai` (its path
/// compiled to native jet code) against the built-in one, and the path evaluation
/// alone, compiled and, with a branch that keeps it in the interpreter, interpreted.
fn script(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/paper1989.rhai");
    let task = cotopp_script::load(&path).unwrap();
    let src = std::fs::read_to_string(&path).unwrap();
    let branching = src.replace("rotation: rot_z(", "rotation: if s < -1.0 { identity() } else { rot_z(");
    let branching = branching.replace("s / 6.0),\n", "s / 6.0) },\n");
    assert_ne!(branching, src);
    let interpreted = cotopp_script::load_str(&branching, "branching.rhai", None).unwrap();
    let grid: Vec<f64> = (0..=1000).map(|i| i as f64 / 1000.0).collect();
    let mut g = c.benchmark_group("script");
    g.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    g.bench_function("load", |b| b.iter(|| black_box(cotopp_script::load(&path).unwrap())));
    g.bench_function("path_eval/1000", |b| b.iter(|| black_box(task.path.eval_many(&grid).unwrap())));
    g.bench_function("path_eval/1000/interpreted", |b| {
        b.iter(|| black_box(interpreted.path.eval_many(&grid).unwrap()))
    });
    g.bench_function("plan/1000", |b| b.iter(|| black_box(cotopp::plan::plan(&task, &Default::default()).unwrap())));
    g.finish();
}

/// The reachability solver on the reference task's coefficients (N = 1 000), without
/// and with the internal force as a decision variable; the six-joint task's six
/// internal forces projected out (N = 1 000) and, for comparison, through the general
/// LP (microlp, N = 200).
fn reachability(c: &mut Criterion) {
    let mut g = c.benchmark_group("reachability");
    g.sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    let timed = |p: topp::Profile| black_box(Trajectory::from_profile(&p).unwrap());
    let pd = paper1989().sample(1000, 1.0).unwrap();
    let shared = pd.with_free_internal_forces();
    g.bench_function("min-norm/reference/1000", |b| {
        b.iter(|| timed(topp::reachability::solve(&pd.constraints, 0.0, 0.0).unwrap()))
    });
    g.bench_function("optimal/reference/1000", |b| {
        b.iter(|| timed(topp::reachability::solve(&shared, 0.0, 0.0).unwrap()))
    });
    g.sample_size(10);
    let six = cotopp::task::reference::paper1989_6dof();
    let rigid = six.sample(1000, 1.0).unwrap().with_free_internal_forces();
    g.bench_function("optimal/six-joint/1000/projected", |b| {
        b.iter(|| timed(topp::TimeOptimal::solve(&topp::Reachability, &rigid, 0.0, 0.0).unwrap()))
    });
    let rigid = six.sample(200, 1.0).unwrap().with_free_internal_forces();
    g.bench_function("optimal/six-joint/200/general-lp", |b| {
        b.iter(|| timed(topp::reachability::solve(&rigid, 0.0, 0.0).unwrap()))
    });
    g.finish();
}

/// Optimal sharing with rigid grasps (six internal forces projected out), the whole
/// plan of the six-joint scripts at N = 1 000, 4 000 and 12 000, with and without
/// friction.
fn rigid(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let mut g = c.benchmark_group("rigid");
    g.sample_size(10).warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(3));
    for name in ["paper1989-6dof.rhai", "lift-and-turn.rhai"] {
        let base = cotopp_script::load(&dir.join(name)).unwrap();
        for friction in [false, true] {
            let task = cotopp::task::Task { friction, ..base.clone() };
            for grid in [1_000usize, 4_000, 12_000] {
                let opt = cotopp::plan::PlanOptions {
                    grid,
                    load_sharing: cotopp::plan::LoadSharing::Optimal,
                    ..Default::default()
                };
                let id = format!("{}{}/optimal", task.name, if friction { "+friction" } else { "" });
                g.bench_with_input(BenchmarkId::new(id, grid), &grid, |b, _| {
                    b.iter(|| black_box(cotopp::plan::plan(&task, &opt).unwrap()))
                });
            }
        }
    }
    g.finish();
}

/// The whole plan of every script in `scripts/`, with and without friction, min-norm
/// and (with point grasps) optimal sharing, at N = 1 000 and 12 000: plan time must
/// grow about linearly with N. (Rigid grasps' optimal sharing: [`rigid`].)
fn scaling(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let mut scripts: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "rhai"))
        .collect();
    scripts.sort();
    let mut g = c.benchmark_group("scaling");
    g.sample_size(10).warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(1));
    for path in scripts {
        let base = cotopp_script::load(&path).unwrap();
        for friction in [false, true] {
            let task = cotopp::task::Task { friction, ..base.clone() };
            let mut sharings = vec![cotopp::plan::LoadSharing::MinNorm];
            if task.internal_dim() == 1 {
                sharings.push(cotopp::plan::LoadSharing::Optimal);
            }
            for load_sharing in sharings {
                for grid in [1_000usize, 12_000] {
                    let name = format!("{}{}/{load_sharing}", task.name, if friction { "+friction" } else { "" });
                    let opt = cotopp::plan::PlanOptions { grid, load_sharing, ..Default::default() };
                    g.bench_with_input(BenchmarkId::new(name, grid), &grid, |b, _| {
                        b.iter(|| black_box(cotopp::plan::plan(&task, &opt).unwrap()))
                    });
                }
            }
        }
    }
    g.finish();
}

/// Robots in use today, rigid grasps, torque + speed + acceleration limits, the whole
/// plan at N = 1 000 (target: two seven-joint arms under 5 ms on one core; min-norm
/// sharing plans on one thread).
fn robots(c: &mut Criterion) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts");
    let mut g = c.benchmark_group("robots");
    g.sample_size(20).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    for name in ["two-pandas.rhai", "two-ur5e.rhai"] {
        let task = cotopp_script::load(&dir.join(name)).unwrap();
        g.bench_function(format!("{}/1000", task.name), |b| {
            b.iter(|| black_box(cotopp::plan::plan(&task, &Default::default()).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench, script, reachability, rigid, scaling, robots);
criterion_main!(benches);
