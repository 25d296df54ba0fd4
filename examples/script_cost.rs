use cotopp::task::ObjectPath as _;
fn main() {
    for body in ["[s, 0.0, 0.0]", "[0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22]", "#{ position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22], rotation: rot_z(PI() * s / 6.0) }"] {
        let src = format!("let t = task(\"x\"); t.object = sphere(1.0, 0.1); t.add_arm(#{{ robot: puma560_3dof(), grasp: point_grasp([0.0,0.0,0.0]) }}); t.path = |s| {body}; t");
        let task = cotopp::script::load_str(&src, "x", None).unwrap();
        let grid: Vec<f64> = (0..10000).map(|i| i as f64 / 10000.0).collect();
        let t0 = std::time::Instant::now();
        let _ = task.path.eval_many(&grid).unwrap();
        println!("{:>8.2?} per eval (batched): {body}", t0.elapsed() / 10000);
    }
}
