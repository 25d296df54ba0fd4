//! `cotopp` command line: plan a task and write its trajectory.

use clap::{Parser, Subcommand};

use cotopp_cli::plot;

#[global_allocator]
static ALLOC: cotopp_script::alloc::Counting<mimalloc::MiMalloc> = cotopp_script::alloc::Counting(mimalloc::MiMalloc);
use cotopp::plan::{Plan, PlanOptions, plan};
use cotopp::task::{Task, reference};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "cotopp", version, about = "Time-optimal motion of cooperating robot arms carrying one object")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a task (default: the reference task, docs/reference-task.md) and print T,
    /// the switching points and the saturated joints.
    Plan(PlanArgs),
    /// Package a task as an FMI 2.0 co-simulation FMU (default: the reference task,
    /// written to target/fmu/cotopp.fmu).
    Fmu {
        /// The task script (.rhai); its folder's scripts go into resources/.
        task: Option<PathBuf>,
        /// Output file.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The FMU shared library (default: libcotopp_fmu.so next to this executable;
        /// build it with `cargo build --release --workspace`).
        #[arg(long)]
        lib: Option<PathBuf>,
    },
    /// Show what the planner makes of a robot (a preset, or a URDF chain): its joints
    /// and limits, or (with --states) its forward kinematics, Jacobian and inverse
    /// dynamics as JSON.
    Robot {
        /// A preset (puma560, puma560-3dof, ur5e, panda) or a URDF file.
        robot: String,
        /// A URDF chain's base link (the robot's base frame).
        #[arg(long)]
        base: Option<String>,
        /// A URDF chain's tip link (the flange).
        #[arg(long)]
        tip: Option<String>,
        /// A JSON list of states {"q": [..], "qd": [..], "qdd": [..], "gravity": [x, y, z]}
        /// (moving joints in chain order; qd, qdd default to 0, gravity to (0, 0, −9.81)
        /// in the base frame): prints each one's flange pose, Jacobian and torques.
        #[arg(long)]
        states: Option<PathBuf>,
    },
    /// Plan a task script at every combination of values of its parameters
    /// (`param(..)` in the script) and write one table: the parameters, T or the
    /// error, the saturated limits, the peak grasp force, the plan time.
    Sweep(SweepArgs),
    /// Validate a task script without planning: it loads, the task is complete, and
    /// the path is reachable within the joint limits on a grid.
    Check {
        /// The task script (.rhai).
        task: PathBuf,
        /// Set a script parameter: NAME=VALUE (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Grid intervals on which the path is checked.
        #[arg(long, default_value_t = 200)]
        grid: usize,
    },
}

#[derive(clap::Args)]
struct SweepArgs {
    /// The task script (.rhai).
    task: PathBuf,
    /// A parameter's values: NAME=FROM:TO:STEP (both ends included), NAME=A,B,… or
    /// NAME=VALUE (repeatable; every combination is planned, the last --set fastest).
    #[arg(long = "set", value_name = "NAME=VALUES")]
    set: Vec<String>,
    /// Write the table to this CSV file (atomically, also every few seconds while
    /// the sweep runs: an interrupted sweep keeps the rows it finished).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Threads (default: every core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Run a sweep of more than 100 000 points.
    #[arg(long)]
    yes: bool,
    #[command(flatten)]
    plan: PlannerArgs,
}

/// How each plan is made: the options `plan` and `sweep` share.
#[derive(clap::Args)]
struct PlannerArgs {
    /// Turn joint friction (viscous and Coulomb) on.
    #[arg(long)]
    friction: bool,
    /// Number of grid intervals in s.
    #[arg(long, default_value_t = 1000)]
    grid: usize,
    /// Scale every torque limit by this factor.
    #[arg(long, default_value_t = 1.0)]
    torque_scale: f64,
    /// Scale every joint speed limit by this factor.
    #[arg(long, default_value_t = 1.0)]
    velocity_scale: f64,
    /// Scale every joint acceleration limit by this factor.
    #[arg(long, default_value_t = 1.0)]
    acceleration_scale: f64,
    /// The time-optimal solver: phase-plane (switching points; exact with viscous
    /// friction) or reachability (TOPP-RA; first-order in the grid, Coulomb friction only).
    #[arg(long, default_value_t = cotopp::topp::Solver::PhasePlane)]
    solver: cotopp::topp::Solver,
    /// Split of the object's wrench: min-norm (W⁺, the paper's) or optimal
    /// (internal forces chosen to minimise T: one with point grasps, six with rigid ones).
    #[arg(long, default_value_t = cotopp::plan::LoadSharing::MinNorm)]
    load_sharing: cotopp::plan::LoadSharing,
}

impl PlannerArgs {
    fn options(&self) -> PlanOptions {
        PlanOptions {
            grid: self.grid,
            torque_scale: self.torque_scale,
            velocity_scale: self.velocity_scale,
            acceleration_scale: self.acceleration_scale,
            algorithm: self.solver,
            load_sharing: self.load_sharing,
            ..Default::default()
        }
    }
}

#[derive(clap::Args)]
struct PlanArgs {
    /// A task script (.rhai); without it, the built-in reference task.
    task: Option<PathBuf>,
    /// Set a script parameter: NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
    /// The six-joint variant of the reference task (rigid grasps, force and moment per arm).
    #[arg(long)]
    six_joint: bool,
    /// Write samples every --dt seconds (and at T) to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Sample interval of --csv and --json [s].
    #[arg(long, default_value_t = 0.001)]
    dt: f64,
    /// Write the plan (T, switching points, saturations, samples) as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the solver's constraint coefficients (a, b, c, d, bounds at every grid
    /// point) as JSON, e.g. for toppra (examples/toppra_side_by_side.py).
    #[arg(long)]
    export_constraints: Option<PathBuf>,
    /// Write SVG figures (phase plane, torques, joints, motion) and an animated
    /// index.html into this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Plan this many times and report the fastest timing (warm caches, for benchmarks).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
    #[command(flatten)]
    planner: PlannerArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}{}", flag_hint(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

/// The command-line flag that sets an option the library refused.
fn flag_hint(e: &(dyn std::error::Error + 'static)) -> &'static str {
    use cotopp::plan::{PlanError, PlanOption};
    match e.downcast_ref::<PlanError>() {
        Some(PlanError::Option(o)) => match o.option() {
            PlanOption::Grid => " (--grid)",
            PlanOption::TorqueScale => " (--torque-scale)",
            PlanOption::VelocityScale => " (--velocity-scale)",
            PlanOption::AccelerationScale => " (--acceleration-scale)",
            PlanOption::Solver => " (--solver reachability)",
            PlanOption::SampleInterval => " (--dt)",
        },
        _ => "",
    }
}

fn run(cli: Cli) -> Result<(), Box<dyn std::error::Error>> {
    match cli.command {
        Command::Plan(args) => {
            if !(args.dt > 0.0 && args.dt.is_finite()) {
                return Err(format!("--dt must be a number > 0, got {}", cotopp::math::human(args.dt)).into());
            }
            let (mut task, sources): (Task, Vec<PathBuf>) = match &args.task {
                Some(path) => {
                    if args.six_joint {
                        return Err("--six-joint selects a built-in task; a script defines its own arms".into());
                    }
                    let l = cotopp_script::load_with(path, &load_options(&args.set)?)?;
                    (l.task, l.sources)
                }
                None if !args.set.is_empty() => {
                    return Err("--set sets a task script's parameters; the built-in tasks have none".into());
                }
                None if args.six_joint => (reference::paper1989_6dof(), Vec::new()),
                None => (reference::paper1989(), Vec::new()),
            };
            let mut outputs: Vec<(&str, PathBuf)> = Vec::new();
            for (flag, path) in
                [("--csv", &args.csv), ("--json", &args.json), ("--export-constraints", &args.export_constraints)]
            {
                if let Some(p) = path {
                    outputs.push((flag, p.clone()));
                }
            }
            if let Some(dir) = &args.plot {
                outputs.extend(plot::FIGURES.iter().chain(&["index.html"]).map(|f| ("--plot", dir.join(f))));
            }
            let inputs: Vec<(&str, PathBuf)> = sources
                .iter()
                .enumerate()
                .map(|(k, p)| (if k == 0 { "the task script" } else { "the imported script" }, p.clone()))
                .collect();
            cotopp::output::distinct(&outputs, &inputs)?;
            task.friction |= args.planner.friction;
            if let Some(note) = task.friction_note() {
                eprintln!("warning: {note}");
            }
            let opt = args.planner.options();
            let mut p = plan(&task, &opt)?;
            for _ in 1..args.repeat {
                let again = plan(&task, &opt)?;
                p.timing.coefficients = p.timing.coefficients.min(again.timing.coefficients);
                p.timing.solve = p.timing.solve.min(again.timing.solve);
                p.timing.total = p.timing.total.min(again.timing.total);
            }
            // The rows every file gets, audited before anything is written or reported.
            let (times, rows) = if args.csv.is_some() || args.json.is_some() {
                p.audited_outputs(args.dt)?
            } else {
                Default::default()
            };
            // Found once for the summary and the JSON (a QP per knot with internal forces).
            let saturations = p.saturations();
            report(&p, &opt, &saturations);
            if let Some(path) = &args.export_constraints {
                cotopp::output::write_atomic(path, |w| {
                    serde_json::to_writer(w, &exported(&p)).map_err(std::io::Error::other)
                })?;
                eprintln!("wrote {}", path.display());
            }
            if let Some(path) = &args.csv {
                p.write_csv(path, &times, &rows)?;
                eprintln!("wrote {}", path.display());
            }
            if let Some(path) = &args.json {
                write_json(&p, path, &times, saturations)?;
                eprintln!("wrote {}", path.display());
            }
            if let Some(dir) = &args.plot {
                let files = plot::write(&p, dir)?;
                eprintln!(
                    "wrote {} files into {} (open {})",
                    files.len(),
                    dir.display(),
                    dir.join("index.html").display()
                );
            }
            Ok(())
        }
        Command::Fmu { task, output, lib } => {
            let exe = std::env::current_exe()?;
            let dir = exe.parent().ok_or("cannot locate the cotopp executable's folder")?;
            let lib = lib.unwrap_or_else(|| dir.join("libcotopp_fmu.so"));
            let out = output.unwrap_or_else(|| default_fmu_path(dir));
            let p = cotopp_fmi::package::package(task.as_deref(), &lib, &out)?;
            println!("wrote {} ({}, GUID {})", p.path.display(), p.layout.model_name, p.layout.guid);
            match &p.duration {
                Ok(t) => println!("with its default parameters and options: T = {} s", seconds(*t)),
                // Written all the same: an instance may set parameters that plan.
                Err(e) => eprintln!("warning: with its default parameters and options the task does not plan: {e}"),
            }
            Ok(())
        }
        Command::Robot { robot, base, tip, states } => {
            let robot = match (cotopp::robot::preset(&robot), base, tip) {
                (Some(r), None, None) => r,
                (Some(_), ..) => {
                    return Err(format!("'{robot}' is a preset: --base and --tip are for URDF files").into());
                }
                (None, Some(base), Some(tip)) => {
                    let chain = cotopp::robot::urdf::UrdfChain { base, tip, torque_limits: true };
                    // Read as a script reads a URDF: a regular file, bounded, UTF-8.
                    let text = cotopp_script::engine::read_text(std::path::Path::new(&robot))?;
                    cotopp::robot::urdf::from_str(&text, &robot, &chain)?
                }
                (None, ..) => {
                    return Err(format!(
                        "'{robot}' is no preset ({}); a URDF file needs --base and --tip",
                        cotopp::robot::PRESETS.join(", ")
                    )
                    .into());
                }
            };
            match states {
                None => print!("{}", cotopp_cli::robot::describe(&robot)),
                Some(path) => {
                    let text = cotopp_script::engine::read_text(&path)?;
                    let states: Vec<cotopp_cli::robot::State> =
                        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
                    let out =
                        cotopp_cli::robot::evaluate(&robot, &states).map_err(|e| format!("{}: {e}", path.display()))?;
                    println!("{}", serde_json::to_string(&out)?);
                }
            }
            Ok(())
        }
        Command::Sweep(args) => cotopp_cli::sweep::run(
            &args.task,
            &args.set,
            args.csv.as_deref(),
            args.threads,
            args.yes,
            &cotopp_sweep::Options { plan: args.plan.options(), friction: args.plan.friction.then_some(true) },
        ),
        Command::Check { task, grid, set } => {
            let t = cotopp_script::load_with(&task, &load_options(&set)?)?.task;
            let pd = t.sample(grid, 1.0)?;
            let joints: Vec<String> = t.arms.iter().map(|a| a.robot.active_joints().len().to_string()).collect();
            println!(
                "ok: task '{}': {} arms ({} moving joints), object {} kg, s ∈ [{}, {}], path reachable within the joint limits at {} points",
                t.name,
                t.arms.len(),
                joints.join(" + "),
                t.object.mass,
                t.s_start,
                t.s_end,
                pd.s.len()
            );
            Ok(())
        }
    }
}

/// Script parameters from `--set NAME=VALUE` flags (read as the type of the
/// script's default when it reads them).
fn load_options(set: &[String]) -> Result<cotopp_script::LoadOptions, String> {
    let mut params = cotopp_script::params::Params::new();
    for spec in set {
        let Some((name, value)) = spec.split_once('=') else {
            return Err(format!("--set {spec}: expected NAME=VALUE"));
        };
        let name = name.trim();
        if !cotopp_script::params::valid_name(name) {
            return Err(format!("--set {spec}: '{name}' is not a parameter name"));
        }
        if params.insert(name.to_string(), cotopp_script::params::Value::Text(value.to_string())).is_some() {
            return Err(format!("--set {spec}: parameter '{name}' is set twice"));
        }
    }
    Ok(cotopp_script::LoadOptions { params, ..Default::default() })
}

/// `target/fmu/cotopp.fmu` of the workspace the executable was built in (it lives in
/// target/<profile>/), else ./cotopp.fmu.
fn default_fmu_path(exe_dir: &std::path::Path) -> PathBuf {
    match exe_dir.parent() {
        Some(target) if target.file_name().is_some_and(|n| n == "target") => target.join("fmu").join("cotopp.fmu"),
        _ => PathBuf::from("cotopp.fmu"),
    }
}

/// A duration as the summary prints it: nine decimals, in scientific notation from
/// 10⁷ s on (a plan of limits scaled far down lasts 1e99 s: not 100 digits).
fn seconds(t: f64) -> String {
    if t.abs() < 1e7 { format!("{t:.9}") } else { format!("{t:.9e}") }
}

/// Prints the summary; a closed pipe (`cotopp plan | head`) is not an error.
fn report(p: &Plan, opt: &PlanOptions, saturations: &[cotopp::plan::Saturation]) {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "task: {} ({} arms, grid N = {}, {} solver, {} load sharing{})",
        p.task.name,
        p.task.arms.len(),
        opt.grid,
        opt.algorithm,
        opt.load_sharing,
        if p.task.friction && p.task.has_friction() { ", joint friction" } else { "" }
    );
    if let Some(why) = &p.fallback {
        let _ = writeln!(out, "note: {why}");
    }
    let _ = writeln!(out, "T = {} s", seconds(p.duration()));
    let t = &p.timing;
    let _ = writeln!(
        out,
        "timing: {:.3} ms in all (coefficients {:.3} ms, solve {:.3} ms)",
        t.total * 1e3,
        t.coefficients * 1e3,
        t.solve * 1e3
    );
    let _ = writeln!(out, "switching points:");
    for sw in p.switches() {
        let _ = writeln!(out, "  s = {:.6}  ṡ = {:.6} 1/s  ({})", sw.s, sw.sd, sw.kind);
    }
    let _ = writeln!(out, "saturated joints:");
    for sat in saturations {
        let _ = writeln!(out, "  {sat}: s ∈ [{:.6}, {:.6}]", sat.s_from, sat.s_to);
    }
    use std::io::Write as _;
    let _ = std::io::stdout().write_all(out.as_bytes());
}

/// What `--export-constraints` writes: the solver's constraints (a, b, c, d, lo, hi,
/// e at every node: `cotopp::topp::Constraints`), what each row is, and every arm's
/// joint path at the nodes, so another solver can be given the same problem either
/// as coefficients or as a joint path with its own constraint classes.
#[derive(serde::Serialize)]
struct Exported<'a> {
    #[serde(flatten)]
    constraints: &'a cotopp::topp::Constraints,
    labels: &'a [cotopp::task::ConstraintLabel],
    /// Per arm: its moving joints' q, q′ and q″ at every node (node-major, moving
    /// joints in chain order).
    joint_path: Vec<[Vec<Vec<f64>>; 3]>,
}

fn exported(p: &Plan) -> Exported<'_> {
    let joint_path = p
        .dynamics
        .joints
        .iter()
        .zip(&p.task.arms)
        .map(|(jp, arm)| {
            let active = arm.robot.active_joints();
            let rows = |v: &[cotopp::math::JVec]| v.iter().map(|x| active.iter().map(|&j| x[j]).collect()).collect();
            [rows(&jp.q), rows(&jp.dq), rows(&jp.ddq)]
        })
        .collect();
    Exported { constraints: &p.dynamics.constraints, labels: p.labels(), joint_path }
}

#[derive(serde::Serialize)]
struct JsonPlan<'a> {
    task: &'a str,
    duration: f64,
    grid: usize,
    switches: &'a [cotopp::topp::SwitchPoint],
    saturations: Vec<cotopp::plan::Saturation>,
    /// The CSV's columns after `time`, with units.
    columns: &'a [cotopp::plan::Column],
    samples: Vec<cotopp::plan::PlanSample>,
}

fn write_json(
    p: &Plan,
    path: &std::path::Path,
    times: &[f64],
    saturations: Vec<cotopp::plan::Saturation>,
) -> Result<(), Box<dyn std::error::Error>> {
    let doc = JsonPlan {
        task: &p.task.name,
        duration: p.duration(),
        grid: p.dynamics.s.len() - 1,
        switches: p.switches(),
        saturations,
        columns: p.layout().columns(),
        samples: times.iter().map(|&t| p.sample(t)).collect(),
    };
    cotopp::output::write_atomic(path, |w| serde_json::to_writer(w, &doc).map_err(std::io::Error::other))?;
    Ok(())
}
