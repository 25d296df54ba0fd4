//! The catalogue of bad inputs in docs/bad-input.md, checked row by row: every task
//! and script row has a case here, and the error a user gets contains the text the
//! table promises. (The FMI rows are checked in fmu/tests/importer.rs.)

#[path = "../../core/tests/common/mod.rs"]
mod common;

use cotopp::plan::{LoadSharing, PlanOptions, plan};
use cotopp::topp::Solver;
use std::collections::BTreeMap;
use std::path::Path;

const ARMS: &str = r#"let t = task("b");
t.object = sphere(1.0, 0.15);
t.add_arm(#{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, -0.06, 0.0]) });
t.add_arm(#{ robot: puma560_3dof(), base: [0.0, 1.0, 0.0], seed: deg([-60, -19, -114]), grasp: point_grasp([0.0, 0.09, 0.0]) });
"#;
const PAPER_PATH: &str = "t.path = |s| #{ position: [0.11 * s + 0.22, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22], rotation: rot_z(PI() * s / 6.0) };\n";

/// A script shipped in `scripts/`.
fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts").join(name)).unwrap()
}

/// (id, expected fragment) of every non-FMI row of the table.
fn rows() -> Vec<(String, String)> {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/bad-input.md")).unwrap();
    doc.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split(" | ").collect();
            let id = cells[0].trim_start_matches("| ").trim_matches('`').to_string();
            let last = cells.last().unwrap().trim_end_matches(" |");
            let frag = last.split('`').nth(1).unwrap_or("").to_string();
            (id, frag)
        })
        // FMI rows: fmu/tests/importer.rs; sweep rows: cli/tests/sweep.rs and the package's tests.
        .filter(|(id, _)| !id.starts_with("fmi-") && !id.starts_with("sweep-"))
        .collect()
}

/// Writes `src` as `<id>.rhai` (with `extra` files beside it) and plans it as the CLI
/// does; returns the error text, or "T = …" for a plan (checked within the limits)
/// with the note of a solver that stood in.
fn run(id: &str, src: &str, opt: PlanOptions, extra: &[(&str, &str)]) -> String {
    run_set(id, src, opt, extra, &[])
}

/// [`run`] with script parameters set as `cotopp plan --set NAME=VALUE` sets them.
fn run_set(id: &str, src: &str, opt: PlanOptions, extra: &[(&str, &str)], set: &[(&str, &str)]) -> String {
    let dir = std::env::temp_dir().join(format!("cotopp-catalogue-{}", std::process::id())).join("scripts");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in extra {
        std::fs::create_dir_all(dir.join(name).parent().unwrap()).unwrap();
        std::fs::write(dir.join(name), text).unwrap();
    }
    let path = dir.join(format!("{id}.rhai"));
    std::fs::write(&path, src).unwrap();
    let params = set.iter().map(|(k, v)| (k.to_string(), cotopp_script::params::Value::Text(v.to_string()))).collect();
    let task = match cotopp_script::load_with(&path, &cotopp_script::LoadOptions { params, ..Default::default() }) {
        Ok(l) => l.task,
        Err(e) => return e.to_string(),
    };
    match plan(&task, &opt) {
        Ok(p) => {
            let a = common::audit::audit(&p, 400);
            // A grid of a few intervals is refined to a few hundred nodes at most;
            // measured 3.7e-5 over a limit there (docs/bad-input.md, `coarse-grid`).
            let tol = if id == "coarse-grid" { 1e-4 } else { 1e-5 };
            assert!(a.worst <= 1.0 + tol, "{id}: planned, but |τ|/τmax = {}", a.worst);
            match &p.fallback {
                None => format!("T = {} s", p.duration()),
                Some(why) => format!("T = {} s (note: {why})", p.duration()),
            }
        }
        Err(e) => e.to_string(),
    }
}

fn task_with(body: &str) -> String {
    format!("{ARMS}{body}t\n")
}

fn with_object(object: &str) -> String {
    task_with(PAPER_PATH).replace("sphere(1.0, 0.15)", object)
}

fn cases() -> BTreeMap<&'static str, String> {
    let d = PlanOptions::default;
    let mut m = BTreeMap::new();
    let mut add = |id: &'static str, s: String| {
        m.insert(id, s);
    };
    add("syntax", run("syntax", "let t = task(\"x\"\n", d(), &[]));
    let mass = || with_object("sphere(mass, 0.15)").replacen("let t", "let mass = param(\"mass\", 1.0);\nlet t", 1);
    add("param-unread", run_set("param-unread", &mass(), d(), &[], &[("mas", "2")]));
    add("param-type", run_set("param-type", &mass(), d(), &[], &[("mass", "heavy")]));
    let twice = mass().replacen("let t", "let again = param(\"mass\", 2.0);\nlet t", 1);
    add("param-two-defaults", run_set("param-two-defaults", &twice, d(), &[], &[]));
    add("runaway-loop", run("runaway-loop", "loop { }\n", d(), &[]));
    add("deep-recursion", run("deep-recursion", "fn f(x) { f(x + 1) } f(1)\n", d(), &[]));
    add("huge-array", run("huge-array", "let a = []; a.pad(50000000, 0); a\n", d(), &[]));
    add("nan-mass", run("nan-mass", &with_object("sphere(0.0 / 0.0, 0.15)"), d(), &[]));
    add(
        "infinite-base",
        run(
            "infinite-base",
            &task_with(PAPER_PATH).replace("base: [0.0, 1.0, 0.0]", "base: [0.0, 1.0 / 0.0, 0.0]"),
            d(),
            &[],
        ),
    );
    add(
        "nan-base-rotation",
        run(
            "nan-base-rotation",
            &task_with(PAPER_PATH)
                .replace("base: [0.0, 1.0, 0.0]", "base: [0.0, 1.0, 0.0], base_rotation: rot_z(0.0 / 0.0)"),
            d(),
            &[],
        ),
    );
    add(
        "short-base",
        run("short-base", &task_with(PAPER_PATH).replace("base: [0.0, 1.0, 0.0]", "base: [0.0, 1.0]"), d(), &[]),
    );
    add("negative-mass", run("negative-mass", &with_object("sphere(-1.0, 0.15)"), d(), &[]));
    add(
        "impossible-inertia",
        run(
            "impossible-inertia",
            &with_object("object(1.0, [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])"),
            d(),
            &[],
        ),
    );
    add("no-path", run("no-path", &task_with(""), d(), &[]));
    add(
        "bad-grasp-limit",
        run(
            "bad-grasp-limit",
            &task_with(PAPER_PATH).replace(
                "grasp: point_grasp([0.0, -0.06, 0.0]) }",
                "grasp: point_grasp([0.0, -0.06, 0.0]), grasp_force_limit: -1.0 }",
            ),
            d(),
            &[],
        ),
    );
    add(
        "bad-speed-limit",
        run(
            "bad-speed-limit",
            &task_with(PAPER_PATH).replace(
                "robot: puma560_3dof(), base: [0.0, 1.0, 0.0]",
                "robot: puma560_3dof().velocity_limit([3.0, 3.0, -3.0, 3.0, 3.0, 3.0]), base: [0.0, 1.0, 0.0]",
            ),
            d(),
            &[],
        ),
    );
    let puma_urdf =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/robots/puma560.urdf"))
            .unwrap();
    let urdf_arm = |file: &str| {
        task_with(PAPER_PATH).replace(
            "robot: puma560_3dof(), base: [0.0, 1.0, 0.0]",
            &format!("robot: urdf(\"{file}\", #{{ base: \"base_link\", tip: \"flange\" }}).lock(4, 0.0).lock(5, 0.0).lock(6, 0.0), base: [0.0, 1.0, 0.0]"),
        )
    };
    add(
        "urdf-planar",
        run(
            "urdf-planar",
            &urdf_arm("robots/planar.urdf"),
            d(),
            &[(
                "robots/planar.urdf",
                &puma_urdf.replace("name=\"joint2\" type=\"revolute\"", "name=\"joint2\" type=\"planar\""),
            )],
        ),
    );
    add(
        "urdf-negative-speed",
        run(
            "urdf-negative-speed",
            &urdf_arm("robots/fast.urdf"),
            d(),
            &[("robots/fast.urdf", &puma_urdf.replacen("velocity=\"0\"", "velocity=\"-2\"", 1))],
        ),
    );
    // A negative mass riding on link 6 (the flange, by a fixed joint) that the link's
    // sum (0.09 − 0.05 kg) would hide.
    let negative = "<link name=\"flange\"><inertial><mass value=\"-0.05\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>";
    add(
        "urdf-negative-mass",
        run(
            "urdf-negative-mass",
            &urdf_arm("robots/light.urdf"),
            d(),
            &[("robots/light.urdf", &puma_urdf.replace("<link name=\"flange\"/>", negative))],
        ),
    );
    // A second link1 (no inertial) after the first: it would stand for it.
    add(
        "urdf-duplicate-link",
        run(
            "urdf-duplicate-link",
            &urdf_arm("robots/twice.urdf"),
            d(),
            &[("robots/twice.urdf", &puma_urdf.replace("</robot>", "<link name=\"link1\"/></robot>"))],
        ),
    );
    let deep = format!(
        "<robot name=\"x\"><link name=\"a\">{}{}</link></robot>",
        "<g>\n".repeat(100_000),
        "</g>\n".repeat(100_000)
    );
    add("urdf-deep-xml", run("urdf-deep-xml", &urdf_arm("robots/deep.urdf"), d(), &[("robots/deep.urdf", &deep)]));
    add("urdf-outside", run("urdf-outside", &urdf_arm("../puma.urdf"), d(), &[("../puma.urdf", &puma_urdf)]));
    add(
        "wrong-grasp",
        run(
            "wrong-grasp",
            &task_with(PAPER_PATH)
                .replace("grasp: point_grasp([0.0, -0.06, 0.0])", "grasp: rigid_grasp([0.0, -0.06, 0.0], identity())"),
            d(),
            &[],
        ),
    );
    add(
        "escape-import",
        run(
            "escape-import",
            &format!("import \"../outside\" as p;\n{}", task_with(PAPER_PATH)),
            d(),
            &[("../outside.rhai", "let x = 1;")],
        ),
    );
    add(
        "no-seed",
        run(
            "no-seed",
            &task_with(PAPER_PATH)
                .replace("seed: deg([69, -9, -196]), ", "")
                .replace("seed: deg([-60, -19, -114]), ", ""),
            d(),
            &[],
        ),
    );
    add("branch-ends", run("branch-ends", &shipped("two-ur5e.rhai").replace("seed: home, ", ""), d(), &[]));
    add("unreachable", run("unreachable", &task_with("t.path = |s| #{ position: [2.0 + s, 0.3, 0.2] };\n"), d(), &[]));
    add(
        "joint-limit",
        run("joint-limit", &task_with("t.path = |s| #{ position: [0.22 - 0.6 * s, 0.3, 0.22] };\n"), d(), &[]),
    );
    add(
        "below-the-floor",
        run("below-the-floor", &task_with("t.path = |s| #{ position: [0.22, 0.3, 0.22 - 0.5 * s] };\n"), d(), &[]),
    );
    add("too-weak", run("too-weak", &task_with(PAPER_PATH), PlanOptions { torque_scale: 0.05, ..d() }, &[]));
    add(
        "heavy-gravity",
        run("heavy-gravity", &task_with(&format!("{PAPER_PATH}t.gravity = [0.0, 0.0, -1e5];\n")), d(), &[]),
    );
    add(
        "short-range",
        run("short-range", &task_with("t.path = line([0.3, 0.3, 0.22], [0.3, 0.3, 0.22000000001]);\n"), d(), &[]),
    );
    add(
        "huge-gear",
        run("huge-gear", &task_with(PAPER_PATH).replacen("puma560_3dof()", "puma560_3dof().gear(1e200)", 1), d(), &[]),
    );
    add(
        "locked-outside",
        run(
            "locked-outside",
            &task_with(PAPER_PATH).replacen("puma560_3dof()", "puma560().lock(4, 100.0).lock(5, 0.0).lock(6, 0.0)", 1),
            d(),
            &[],
        ),
    );
    add(
        "no-limits",
        run(
            "no-limits",
            &task_with(PAPER_PATH).replace("puma560_3dof()", "puma560_3dof().no_torque_limit()"),
            d(),
            &[],
        ),
    );
    add(
        "unreachable-end-speed",
        run("unreachable-end-speed", &task_with(&format!("{PAPER_PATH}t.s_end = 0.05;\nt.sd_end = 4.0;\n")), d(), &[]),
    );
    add(
        "huge-boundary-speed",
        run("huge-boundary-speed", &task_with(&format!("{PAPER_PATH}t.sd_start = 1e300;\n")), d(), &[]),
    );
    add(
        "speed-only",
        run(
            "speed-only",
            &task_with(PAPER_PATH).replace("puma560_3dof()", "puma560_3dof().no_torque_limit().velocity_limit(2.0)"),
            d(),
            &[],
        ),
    );
    add(
        "crawling-limits",
        run(
            "crawling-limits",
            &task_with(PAPER_PATH).replace("robot: puma560_3dof(),", "robot: puma560_3dof().velocity_limit(3.0),"),
            PlanOptions { velocity_scale: 1e-150, ..d() },
            &[],
        ),
    );
    add(
        "nan-path",
        run("nan-path", &task_with("t.path = |s| #{ position: [0.3, 0.3 + sqrt(s - 0.5), 0.22] };\n"), d(), &[]),
    );
    add(
        "path-fails",
        run(
            "path-fails",
            &task_with(
                "t.path = |s| { if s.value > 0.5 { throw \"off the map\"; } #{ position: [0.3, 0.3, 0.22 + 0.05 * s] } };\n",
            ),
            PlanOptions { grid: 4, ..d() },
            &[],
        ),
    );
    add(
        "reversed-range",
        run("reversed-range", &task_with(&format!("{PAPER_PATH}t.s_start = 1.0; t.s_end = 0.0;\n")), d(), &[]),
    );
    add(
        "zero-length",
        run("zero-length", &task_with("t.path = compose([line([0.3, 0.3, 0.22], [0.3, 0.3, 0.22])]);\n"), d(), &[]),
    );
    add(
        "cusp",
        run(
            "cusp",
            &task_with("t.path = |s| #{ position: [0.3 + 0.1 * (s - 0.5) * (s - 0.5), 0.3, 0.22] };\n"),
            d(),
            &[],
        ),
    );
    add("still-path", run("still-path", &task_with("t.path = |s| [0.3, 0.4, 0.22];\n"), d(), &[]));
    add(
        "turn-about-grasp-line",
        run(
            "turn-about-grasp-line",
            &task_with("t.path = |s| #{ position: [0.3, 0.3 + 0.05 * s, 0.22], rotation: rot_y(0.5 * s) };\n"),
            d(),
            &[],
        ),
    );
    add("fast-end", run("fast-end", &task_with(&format!("{PAPER_PATH}t.sd_end = 100.0;\n")), d(), &[]));
    add(
        "eased-path",
        run(
            "eased-path",
            &task_with(&format!(
                "{}t.friction = true;\n",
                PAPER_PATH
                    .replace(
                        "t.path = |s| #{",
                        "t.path = |u| { let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u); #{"
                    )
                    .replace("};\n", "} };\n")
            )),
            d(),
            &[],
        ),
    );
    add(
        "eased-inside",
        run(
            "eased-inside",
            &task_with(
                &PAPER_PATH
                    .replace(
                        "t.path = |s| #{",
                        "t.path = |u| { let s = 0.5 + 4.0 * (u - 0.5) * (u - 0.5) * (u - 0.5); #{",
                    )
                    .replace("};\n", "} };\n"),
            ),
            d(),
            &[],
        ),
    );
    add(
        "friction-reachability",
        run(
            "friction-reachability",
            &task_with(&format!("{PAPER_PATH}t.friction = true;\n")),
            PlanOptions { algorithm: Solver::Reachability, ..d() },
            &[],
        ),
    );
    add(
        "optimal-too-many-rows",
        run(
            "optimal-too-many-rows",
            &shipped("paper1989-6dof.rhai").replace("r_o),\n", "r_o),\n    grasp_force_limit: 150.0,\n"),
            PlanOptions { load_sharing: LoadSharing::Optimal, ..d() },
            &[("lib/paper.rhai", &shipped("lib/paper.rhai"))],
        ),
    );
    add(
        "optimal-weak-arms",
        run(
            "optimal-weak-arms",
            &shipped("paper1989-6dof.rhai"),
            PlanOptions { load_sharing: LoadSharing::Optimal, torque_scale: 0.05, ..d() },
            &[("lib/paper.rhai", &shipped("lib/paper.rhai"))],
        ),
    );
    add(
        "bad-torque-scale",
        run("bad-torque-scale", &task_with(PAPER_PATH), PlanOptions { torque_scale: 0.0, ..d() }, &[]),
    );
    // Paths whose jets disagree with their values.
    let paper_with = |x: &str, rot: &str| {
        task_with(&format!(
            "t.path = |s| #{{ position: [{x}, 0.33 * sin(PI() * s / 3.0) + 0.22, 0.22], rotation: rot_z({rot}) }};\n"
        ))
    };
    add(
        "value-only-path",
        run(
            "value-only-path",
            &task_with(
                "t.path = |s| { let x = s.value; #{ position: [0.11*x + 0.22, 0.33*sin(PI()*x/3.0) + 0.22, 0.22], rotation: rot_z(PI()*x/6.0) } };\n",
            ),
            d(),
            &[],
        ),
    );
    add(
        "value-jump",
        run(
            "value-jump",
            &paper_with("0.11 * s + 0.22 + (if s.value < 0.5 { 0.0 } else { 0.02 })", "PI() * s / 6.0"),
            d(),
            &[],
        ),
    );
    add(
        "rotation-jump",
        run(
            "rotation-jump",
            &paper_with("0.11 * s + 0.22", "PI() * s / 6.0 + (if s.value < 0.5 { 0.0 } else { 0.1 })"),
            d(),
            &[],
        ),
    );
    add("reversal", run("reversal", &paper_with("0.11 * abs(s - 0.5) + 0.22", "PI() * s / 6.0"), d(), &[]));
    add(
        "corner",
        run(
            "corner",
            &task_with(
                "t.path = |s| if s.value < 0.5 { #{ position: [0.3 + 0.1 * s, 0.3, 0.22] } } else { #{ position: [0.35, 0.3 + 0.1 * (s - 0.5), 0.22] } };\n",
            ),
            d(),
            &[],
        ),
    );
    add(
        "curvature-break",
        run(
            "curvature-break",
            &paper_with(
                "0.11 * s + 0.22 + (if s.value < 0.5 { 0.0 } else { 0.05 * (s - 0.5) * (s - 0.5) })",
                "PI() * s / 6.0",
            ),
            d(),
            &[],
        ),
    );
    add(
        "powers",
        run(
            "powers",
            &paper_with("0.11 * s ** 1 + 0.22 + 0.0 * pow(s, 1.0) + 0.0 * s ** 0", "PI() * s / 6.0"),
            d(),
            &[],
        ),
    );
    let single = |k: &str| {
        format!(
            "let t = task(\"one\");\nt.object = sphere(1.0, 0.15);\nt.add_arm(#{{ robot: puma560_3dof(), seed: deg([69, -9, -196]), grasp: point_grasp([0.0, 0.0, 0.0]) }});\nt.path = |s| [0.22 + {k} * s, 0.22 + {k} * s, 0.22];\nt\n"
        )
    };
    add("singular-arm", run("singular-arm", &single("0.31151701527569453"), d(), &[]));
    add("near-singular-arm", run("near-singular-arm", &single("0.3115"), d(), &[]));
    let native = |range: &str| {
        task_with(&format!("t.path = compose([line([0.22, 0.22, 0.22], [0.30, 0.30, 0.22])]);\n{range}\n"))
    };
    add("past-native-end", run("past-native-end", &native("t.s_end = 0.2;"), d(), &[]));
    add("before-native-start", run("before-native-start", &native("t.s_start = -0.1;"), d(), &[]));
    add("coarse-grid", run("coarse-grid", &task_with(PAPER_PATH), PlanOptions { grid: 2, ..d() }, &[]));
    add(
        "absurd-inertia",
        run(
            "absurd-inertia",
            &with_object("object(1.0, [[1e300, 0.0, 0.0], [0.0, 1e300, 0.0], [0.0, 0.0, 1e300]])"),
            d(),
            &[],
        ),
    );
    add("huge-grid", run("huge-grid", &task_with(PAPER_PATH), PlanOptions { grid: usize::MAX, ..d() }, &[]));
    // Within the budget as sampled, not with the 112 rows per node that its six
    // internal forces project into (it took 4.0 GB and 11 s before they were counted).
    add(
        "huge-grid-optimal",
        run(
            "huge-grid-optimal",
            &shipped("paper1989-6dof.rhai"),
            PlanOptions { load_sharing: LoadSharing::Optimal, grid: 300_000, ..d() },
            &[("lib/paper.rhai", &shipped("lib/paper.rhai"))],
        ),
    );
    // Scripts that would crash, hang or flood the host.
    add("import-self", run("import-self", "import \"import-self\" as me;\n1\n", d(), &[]));
    add(
        "import-cycle",
        run(
            "import-cycle",
            "import \"cyc-a\" as a;\n1\n",
            d(),
            &[("cyc-a.rhai", "import \"cyc-b\" as b;\n"), ("cyc-b.rhai", "import \"cyc-a\" as a;\n")],
        ),
    );
    add(
        "plan-budget",
        run(
            "plan-budget",
            &task_with(
                "t.path = |s| { let a = 0; for i in 0..300000 { a += 1; } #{ position: [0.3, 0.3, 0.22 + 0.05 * s] } };\n",
            ),
            d(),
            &[],
        ),
    );
    add("bom", run("bom", &format!("\u{feff}{}", task_with(PAPER_PATH)), d(), &[]));
    add(
        "too-many-lines",
        run("too-many-lines", &format!("{}{}", "\n".repeat(70_000), task_with(PAPER_PATH)), d(), &[]),
    );
    m
}

/// A FIFO as the script: refused at once, not read (which would block forever).
#[test]
fn a_pipe_or_device_as_the_script_is_refused_without_reading_it() {
    let dir = std::env::temp_dir().join(format!("cotopp-catalogue-fifo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.rhai");
    let _ = std::fs::remove_file(&fifo);
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    for p in [fifo.as_path(), Path::new("/dev/zero"), dir.as_path()] {
        let e = cotopp_script::load(p).err().expect("refused").to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    // Imported too.
    std::fs::write(dir.join("imports.rhai"), "import \"fifo\" as f;\n1\n").unwrap();
    let e = cotopp_script::load(&dir.join("imports.rhai")).err().expect("refused").to_string();
    assert!(e.contains("not a regular file"), "{e}");
}

#[test]
fn every_row_of_the_catalogue_holds() {
    let rows = rows();
    let mut cases = cases();
    assert!(rows.len() >= 25, "the table has only {} rows", rows.len());
    for (id, frag) in &rows {
        let got = cases
            .remove(id.as_str())
            .unwrap_or_else(|| panic!("docs/bad-input.md row `{id}` has no case in tests/catalogue.rs"));
        eprintln!("{id}: {got}");
        assert!(got.contains(frag.as_str()), "row `{id}`: the user sees\n  {got}\nbut the table promises\n  {frag}");
    }
    assert!(cases.is_empty(), "cases missing from docs/bad-input.md: {:?}", cases.keys().collect::<Vec<_>>());
}
