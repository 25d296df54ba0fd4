//! One FMU instance: the FMI 2.0 co-simulation state machine over a cotopp plan.
//! Safe Rust; every method returns `Err(message)` for the C layer to log.

use crate::types::{CallbackFunctions, ComponentEnvironment, Logger, Status};
use cotopp::plan::{LoadSharing, MAX_GRID, Plan, PlanOptions, plan};
use cotopp::topp::Solver;
use cotopp_fmi::variables::LAYOUT_FILE;
use cotopp_fmi::variables::{DEFAULT_GRID, vr};
use cotopp_fmi::variables::{Kind, Layout};
use cotopp_script::params::Value;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    StepComplete,
    Terminated,
    Error,
}

/// The parameters (all fixed: settable until initialisation ends).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub task: String,
    pub grid: i32,
    pub torque_scale: f64,
    pub start_time: f64,
    pub velocity_scale: f64,
    pub acceleration_scale: f64,
    pub solver: Solver,
    pub load_sharing: LoadSharing,
    /// The task script's numeric parameters, as [`Layout::params`] lists them.
    pub script: Vec<f64>,
}

impl Params {
    fn defaults(layout: &Layout) -> Self {
        Self {
            task: layout.task.clone(),
            script: layout.params.iter().map(|p| p.default).collect(),
            grid: DEFAULT_GRID,
            torque_scale: 1.0,
            start_time: 0.0,
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            solver: Solver::PhasePlane,
            load_sharing: LoadSharing::MinNorm,
        }
    }
}

/// Everything a get/set FMU state saves (the plan itself is shared, not copied).
#[derive(Clone)]
pub struct Snapshot {
    params: Params,
    t_start: f64,
    time: f64,
    phase: Phase,
    plan: Option<(Params, Arc<Plan>)>,
}

/// The logger and its environment pointer, as the master gave them.
#[derive(Clone, Copy)]
pub struct Log {
    pub logger: Logger,
    pub env: ComponentEnvironment,
}
// The master's environment pointer is only handed back to the master's logger.
unsafe impl Send for Log {}
unsafe impl Sync for Log {}

pub struct Instance {
    pub name: CString,
    pub log: Log,
    pub logging: bool,
    resources: PathBuf,
    pub layout: Layout,
    /// The layout's Real value references (read by every get and set).
    reals: cotopp_fmi::variables::Reals,
    params: Params,
    t_start: f64,
    time: f64,
    /// The plan and the parameters it was made with.
    plan: Option<(Params, Arc<Plan>)>,
    /// Real outputs by value reference (CSV order), then duration, torqueScale, startTime,
    /// velocityScale, accelerationScale.
    outputs: Vec<f64>,
    done: bool,
    pub phase: Phase,
    /// Keeps strings returned by fmi2GetString alive until the next call.
    pub strings: Vec<CString>,
}

type Res<T> = Result<T, String>;

/// One message to the master's logger, if it gave one.
fn log_to(log: Log, name: &CString, status: Status, category: &str, msg: &str) {
    if let Some(logger) = log.logger {
        let cat = CString::new(category).unwrap_or_default();
        let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the master gave this logger; "%s" consumes exactly one C string.
        unsafe { logger(log.env, name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), text.as_ptr()) };
    }
}

/// gridPoints the FMU accepts: the planner's own bound (its memory budget may refuse
/// a large grid for a large task at planning time, with an error).
fn check_grid(v: i32) -> Res<()> {
    if !(2..=MAX_GRID as i64).contains(&(v as i64)) {
        return Err(format!("gridPoints must be in 2..={MAX_GRID}, got {v}"));
    }
    Ok(())
}

/// Parses an FMI resource location (`file:///…`, `file:/…`, percent-encoded) or a plain path.
pub fn resource_dir(uri: &str) -> Res<PathBuf> {
    if uri.starts_with("file:") {
        let u = url::Url::parse(uri).map_err(|e| format!("resource location '{uri}' is not a valid URI: {e}"))?;
        return u.to_file_path().map_err(|_| format!("resource location '{uri}' is not a local file URI"));
    }
    if Path::new(uri).is_absolute() {
        return Ok(PathBuf::from(uri));
    }
    Err(format!("resource location '{uri}' is neither a file: URI nor an absolute path"))
}

impl Instance {
    pub fn new(name: &str, guid: &str, resource_uri: &str, cb: &CallbackFunctions, logging: bool) -> Res<Self> {
        let resources = resource_dir(resource_uri)?;
        let lf = resources.join(LAYOUT_FILE);
        let text = std::fs::read_to_string(&lf)
            .map_err(|e| format!("cannot read {}: {e} (is the resource location right?)", lf.display()))?;
        let layout: Layout = serde_json::from_str(&text).map_err(|e| format!("{} is damaged: {e}", lf.display()))?;
        if layout.guid != guid {
            return Err(format!("GUID mismatch: the master passed {guid}, this FMU is {}", layout.guid));
        }
        let params = Params::defaults(&layout);
        let n = layout.real_variables();
        let mut inst = Self {
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            log: Log { logger: cb.logger, env: cb.component_environment },
            logging,
            resources,
            reals: layout.reals(),
            layout,
            params,
            t_start: 0.0,
            time: 0.0,
            plan: None,
            outputs: vec![0.0; n],
            done: false,
            phase: Phase::Instantiated,
            strings: Vec::new(),
        };
        inst.sync_params();
        Ok(inst)
    }

    /// Sends a message to the master's logger (always for errors; others if logging is on).
    pub fn log(&self, status: Status, category: &str, msg: &str) {
        if status != Status::Error && status != Status::Fatal && !self.logging {
            return;
        }
        log_to(self.log, &self.name, status, category, msg);
    }

    fn sync_params(&mut self) {
        self.outputs[self.reals.torque_scale as usize] = self.params.torque_scale;
        self.outputs[self.reals.start_time as usize] = self.params.start_time;
        self.outputs[self.reals.velocity_scale as usize] = self.params.velocity_scale;
        self.outputs[self.reals.acceleration_scale as usize] = self.params.acceleration_scale;
    }

    fn require(&self, ok: &[Phase], what: &str) -> Res<()> {
        if ok.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!("{what} is not allowed in state {:?} (allowed: {ok:?})", self.phase))
        }
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Res<()> {
        self.require(&[Phase::Instantiated], "fmi2SetupExperiment")?;
        if !start.is_finite() {
            return Err(format!("start time {start} is not a finite number"));
        }
        if let Some(s) = stop {
            if s.is_nan() {
                return Err("stop time is NaN, not a number".into());
            }
            if !(s >= start) {
                return Err(format!("stop time {s} is before the start time {start}"));
            }
        }
        self.t_start = start;
        self.time = start;
        Ok(())
    }

    pub fn enter_initialization(&mut self) -> Res<()> {
        self.require(&[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    pub fn exit_initialization(&mut self) -> Res<()> {
        self.require(&[Phase::Initialization], "fmi2ExitInitializationMode")?;
        // A failed plan leaves the instance unusable until fmi2Reset; calls in the
        // wrong state or with bad arguments are refused without changing state.
        if let Err(e) = self.ensure_plan() {
            self.phase = Phase::Error;
            return Err(e);
        }
        self.time = self.t_start;
        self.update_outputs();
        self.phase = Phase::StepComplete;
        Ok(())
    }

    /// The task script: an absolute path as given, or a name inside resources/ (after
    /// symlinks); never a file outside it by `..`, never one that is not a `.rhai`
    /// script (a script error would quote the file's first words).
    fn script_path(&self, task: &str) -> Res<PathBuf> {
        let p = Path::new(task);
        if p.extension().is_none_or(|x| x != "rhai") {
            return Err(format!("task '{task}' must name a .rhai script"));
        }
        if p.is_absolute() {
            return Ok(p.to_path_buf());
        }
        let outside =
            || format!("task '{task}' is outside the FMU's resources (a relative name must stay inside resources/)");
        if p.components().any(|c| !matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir)) {
            return Err(outside());
        }
        let path = self.resources.join(p);
        match (path.canonicalize(), self.resources.canonicalize()) {
            (Ok(real), Ok(base)) if !real.starts_with(&base) => Err(outside()),
            _ => Ok(path),
        }
    }

    /// Plans with the current parameters unless a plan for them exists; the duration
    /// output follows the plan either way.
    fn ensure_plan(&mut self) -> Res<Arc<Plan>> {
        let p = self.plan_for(&self.params)?;
        self.outputs[self.reals.duration as usize] = p.duration();
        self.plan = Some((self.params.clone(), p.clone()));
        Ok(p)
    }

    /// The plan for `params`: the one kept if it was made with them, else a new one.
    /// Changes nothing in the instance (logging aside).
    fn plan_for(&self, params: &Params) -> Res<Arc<Plan>> {
        if let Some((p, plan)) = &self.plan
            && p == params
        {
            return Ok(plan.clone());
        }
        let path = self.script_path(&params.task)?;
        let (log, name) = (self.log, self.name.clone());
        // A script's print goes to the master's logger (capped by the sandbox).
        let print: cotopp_script::engine::PrintSink =
            Arc::new(move |s: &str| log_to(log, &name, Status::Ok, "logAll", &format!("[script] {s}")));
        // The script parameters the master changed (one left at its default is the
        // script's own choice, and a script that does not read it is not wrong).
        let mut set = cotopp_script::params::Params::new();
        for (p, &v) in self.layout.params.iter().zip(&params.script) {
            if v != p.default {
                let v = if p.integer { Value::Integer(v as i64) } else { Value::Number(v) };
                set.insert(p.name.clone(), v);
            }
        }
        let task = cotopp_script::load_with(&path, &cotopp_script::LoadOptions { print, params: set })
            .map_err(|e| format!("task script: {e}"))?
            .task;
        let arms: Vec<Vec<usize>> =
            task.arms.iter().map(|a| a.robot.active_joints().iter().map(|j| j + 1).collect()).collect();
        if arms != self.layout.arms {
            return Err(format!(
                "the task '{}' has moving joints {arms:?} per arm, but this FMU was built for {:?}; package an FMU for it with `cotopp fmu {}`",
                task.name,
                self.layout.arms,
                path.display()
            ));
        }
        check_grid(params.grid)?;
        let opt = PlanOptions {
            grid: params.grid as usize,
            torque_scale: params.torque_scale,
            velocity_scale: params.velocity_scale,
            acceleration_scale: params.acceleration_scale,
            algorithm: params.solver,
            load_sharing: params.load_sharing,
            ..Default::default()
        };
        let p = Arc::new(plan(&task, &opt).map_err(|e| format!("planning failed: {e}{}", variable_hint(&e)))?);
        if let Some(why) = &p.fallback {
            self.log(Status::Warning, "logStatusWarning", &format!("'{}': {why}", task.name));
        }
        self.log(Status::Ok, "logStatusOk", &format!("planned '{}': T = {} s", task.name, p.duration()));
        Ok(p)
    }

    fn update_outputs(&mut self) {
        if let Some((_, p)) = &self.plan {
            let n = self.reals.outputs;
            self.done = p.write_outputs(self.time - self.params.start_time, &mut self.outputs[..n]);
        }
    }

    pub fn do_step(&mut self, current: f64, step: f64) -> Res<()> {
        self.require(&[Phase::StepComplete], "fmi2DoStep")?;
        if !(step >= 0.0 && step.is_finite()) {
            return Err(format!("communication step size {step} must be finite and ≥ 0"));
        }
        let tol = 1e-9 * (1.0 + self.time.abs());
        if !((current - self.time).abs() <= tol) {
            return Err(format!(
                "currentCommunicationPoint {current} does not match the FMU's time {} (steps must continue where the last one ended)",
                self.time
            ));
        }
        self.time = current + step;
        self.update_outputs();
        Ok(())
    }

    pub fn terminate(&mut self) -> Res<()> {
        self.require(&[Phase::StepComplete, Phase::Initialization], "fmi2Terminate")?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// Back to the state right after instantiation (parameters at their defaults).
    pub fn reset(&mut self) {
        self.params = Params::defaults(&self.layout);
        self.t_start = 0.0;
        self.time = 0.0;
        self.done = false;
        self.outputs.iter_mut().for_each(|v| *v = 0.0);
        self.sync_params();
        self.phase = Phase::Instantiated;
        // Keep the plan: a later initialisation with the same parameters reuses it.
    }

    fn outputs_ready(&mut self) -> Res<()> {
        match self.phase {
            Phase::Instantiated => Err("outputs are available from initialisation mode on".into()),
            // Calculated values may be read during initialisation: plan on demand.
            Phase::Initialization => {
                self.ensure_plan()?;
                self.time = self.t_start;
                self.update_outputs();
                Ok(())
            }
            _ => Ok(()),
        }
    }

    pub fn get_real(&mut self, r: u32) -> Res<f64> {
        if let Some(k) = self.layout.param_at(Kind::Real, r) {
            return Ok(self.params.script[k]);
        }
        let reals = &self.reals;
        if [reals.torque_scale, reals.start_time, reals.velocity_scale, reals.acceleration_scale].contains(&r) {
            return Ok(self.outputs[r as usize]);
        }
        if r > self.reals.duration {
            return Err(format!("unknown Real value reference {r}"));
        }
        self.outputs_ready()?;
        Ok(self.outputs[r as usize])
    }

    pub fn get_integer(&mut self, r: u32) -> Res<i32> {
        if let Some(k) = self.layout.param_at(Kind::Integer, r) {
            return Ok(self.params.script[k] as i32);
        }
        if r == vr::GRID_POINTS { Ok(self.params.grid) } else { Err(format!("unknown Integer value reference {r}")) }
    }

    pub fn get_boolean(&mut self, r: u32) -> Res<bool> {
        if r != vr::DONE {
            return Err(format!("unknown Boolean value reference {r}"));
        }
        self.outputs_ready()?;
        Ok(self.done)
    }

    pub fn get_string(&mut self, r: u32) -> Res<String> {
        match r {
            vr::TASK => Ok(self.params.task.clone()),
            vr::SOLVER => Ok(self.params.solver.to_string()),
            vr::LOAD_SHARING => Ok(self.params.load_sharing.to_string()),
            _ => Err(format!("unknown String value reference {r}")),
        }
    }

    fn settable(&self, name: &str) -> Res<()> {
        self.require(&[Phase::Instantiated, Phase::Initialization], &format!("setting the fixed parameter '{name}'"))
    }

    fn name_of(&self, kind: Kind, r: u32) -> Option<String> {
        self.layout.variables().into_iter().find(|v| v.kind == kind && v.vr == r).map(|v| v.name)
    }

    pub fn set_real(&mut self, r: u32, v: f64) -> Res<()> {
        if let Some(k) = self.layout.param_at(Kind::Real, r) {
            let name = self.layout.params[k].variable();
            self.settable(&name)?;
            if !v.is_finite() {
                return Err(format!("{name} must be finite, got {v}"));
            }
            self.params.script[k] = v;
            return Ok(());
        }
        if r == self.reals.torque_scale {
            self.settable("torqueScale")?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("torqueScale must be finite and > 0, got {v}"));
            }
            self.params.torque_scale = v;
        } else if r == self.reals.start_time {
            self.settable("startTime")?;
            if !v.is_finite() {
                return Err(format!("startTime must be finite, got {v}"));
            }
            self.params.start_time = v;
        } else if r == self.reals.velocity_scale || r == self.reals.acceleration_scale {
            let speed = r == self.reals.velocity_scale;
            let name = if speed { "velocityScale" } else { "accelerationScale" };
            self.settable(name)?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("{name} must be finite and > 0, got {v}"));
            }
            *(if speed { &mut self.params.velocity_scale } else { &mut self.params.acceleration_scale }) = v;
        } else {
            return Err(match self.name_of(Kind::Real, r) {
                Some(n) => format!("'{n}' is not a parameter and cannot be set"),
                None => format!("unknown Real value reference {r}"),
            });
        }
        self.sync_params();
        Ok(())
    }

    pub fn set_integer(&mut self, r: u32, v: i32) -> Res<()> {
        if let Some(k) = self.layout.param_at(Kind::Integer, r) {
            self.settable(&self.layout.params[k].variable())?;
            self.params.script[k] = v as f64;
            return Ok(());
        }
        if r != vr::GRID_POINTS {
            return Err(format!("unknown Integer value reference {r}"));
        }
        self.settable("gridPoints")?;
        check_grid(v)?;
        self.params.grid = v;
        Ok(())
    }

    pub fn set_boolean(&mut self, r: u32, _v: bool) -> Res<()> {
        Err(match self.name_of(Kind::Boolean, r) {
            Some(n) => format!("'{n}' is an output and cannot be set"),
            None => format!("unknown Boolean value reference {r}"),
        })
    }

    pub fn set_string(&mut self, r: u32, v: &str) -> Res<()> {
        match r {
            vr::SOLVER => {
                self.settable("solver")?;
                self.params.solver = v.parse().map_err(|e| format!("solver: {e}"))?;
                return Ok(());
            }
            vr::LOAD_SHARING => {
                self.settable("loadSharing")?;
                self.params.load_sharing = v.parse().map_err(|e| format!("loadSharing: {e}"))?;
                return Ok(());
            }
            vr::TASK => {}
            _ => return Err(format!("unknown String value reference {r}")),
        }
        self.settable("task")?;
        self.script_path(v)?;
        self.params.task = v.into();
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            params: self.params.clone(),
            t_start: self.t_start,
            time: self.time,
            phase: self.phase,
            plan: self.plan.clone(),
        }
    }

    /// Applies a saved state all or nothing: it is checked, and its plan made (or
    /// the kept one reused), before anything of the instance changes.
    pub fn restore(&mut self, s: &Snapshot) -> Res<()> {
        if s.phase == Phase::Error {
            return Err("cannot restore a state saved in the error state".into());
        }
        s.validate()?;
        if s.params.script.len() != self.layout.params.len() {
            return Err(format!(
                "the state is invalid: it has {} script parameters, this FMU {}",
                s.params.script.len(),
                self.layout.params.len()
            ));
        }
        self.script_path(&s.params.task)?;
        let plan = match &s.plan {
            Some(p) => Some(p.clone()),
            // A deserialised state carries no plan: make (or reuse) it.
            None if matches!(s.phase, Phase::StepComplete | Phase::Terminated) => {
                Some((s.params.clone(), self.plan_for(&s.params)?))
            }
            None => self.plan.clone(),
        };
        self.params = s.params.clone();
        self.t_start = s.t_start;
        self.time = s.time;
        self.phase = s.phase;
        self.plan = plan;
        self.sync_params();
        let duration = self.reals.duration as usize;
        match &self.plan {
            Some((p, plan)) if *p == self.params => self.outputs[duration] = plan.duration(),
            // The outputs and the duration read 0 until a plan exists.
            _ => self.outputs[..=duration].fill(0.0),
        }
        self.update_outputs();
        Ok(())
    }
}

/// The state format and its version: a state of another version is refused.
const MAGIC: &[u8; 8] = b"COTOPP05";

impl Snapshot {
    pub fn serialize(&self) -> Vec<u8> {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&self.params.grid.to_le_bytes());
        let p = &self.params;
        for v in [p.torque_scale, p.start_time, self.t_start, self.time, p.velocity_scale, p.acceleration_scale] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.push(self.phase as u8);
        b.push(self.params.solver as u8);
        b.push(self.params.load_sharing as u8);
        b.extend_from_slice(&(self.params.task.len() as u64).to_le_bytes());
        b.extend_from_slice(self.params.task.as_bytes());
        for v in &self.params.script {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    pub fn deserialize(b: &[u8]) -> Res<Self> {
        let bad = || "not a cotopp FMU state (wrong size or magic)".to_string();
        // Magic, grid, six reals, three codes, the task's length: then the task and
        // the script parameters' values.
        const TASK: usize = 8 + 4 + 48 + 3 + 8;
        if b.len() < TASK || &b[..8] != MAGIC {
            return Err(bad());
        }
        let f = |o: usize| f64::from_le_bytes(b[o..o + 8].try_into().unwrap());
        let grid = i32::from_le_bytes(b[8..12].try_into().unwrap());
        let phase = match b[60] {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::StepComplete,
            3 => Phase::Terminated,
            _ => return Err(bad()),
        };
        let solver = match b[61] {
            0 => Solver::PhasePlane,
            1 => Solver::Reachability,
            _ => return Err(bad()),
        };
        let load_sharing = match b[62] {
            0 => LoadSharing::MinNorm,
            1 => LoadSharing::Optimal,
            _ => return Err(bad()),
        };
        let len = u64::from_le_bytes(b[63..TASK].try_into().unwrap());
        let end =
            usize::try_from(len).ok().and_then(|l| l.checked_add(TASK)).filter(|&e| e <= b.len()).ok_or_else(bad)?;
        if !(b.len() - end).is_multiple_of(8) {
            return Err(bad());
        }
        let task = String::from_utf8(b[TASK..end].to_vec()).map_err(|_| bad())?;
        let script: Vec<f64> = (end..b.len()).step_by(8).map(f).collect();
        let (torque_scale, start_time, velocity_scale, acceleration_scale) = (f(12), f(20), f(44), f(52));
        let params = Params {
            task,
            grid,
            torque_scale,
            start_time,
            velocity_scale,
            acceleration_scale,
            solver,
            load_sharing,
            script,
        };
        let snap = Snapshot { params, t_start: f(28), time: f(36), phase, plan: None };
        snap.validate()?;
        Ok(snap)
    }

    /// What every state must satisfy to be applied (a deserialised one may be junk).
    fn validate(&self) -> Res<()> {
        let p = &self.params;
        check_grid(p.grid).map_err(|e| format!("the state is invalid: {e}"))?;
        for (name, v) in [
            ("torqueScale", p.torque_scale),
            ("velocityScale", p.velocity_scale),
            ("accelerationScale", p.acceleration_scale),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("the state is invalid: {name} {v} must be finite and > 0"));
            }
        }
        for (what, v) in [("startTime", p.start_time), ("its start time", self.t_start), ("its time", self.time)] {
            if !v.is_finite() {
                return Err(format!("the state is invalid: {what} is {v}, not a finite number"));
            }
        }
        if self.time < self.t_start {
            return Err(format!(
                "the state is invalid: its time {} is before its start time {}",
                self.time, self.t_start
            ));
        }
        if let Some(v) = p.script.iter().find(|v| !v.is_finite()) {
            return Err(format!("the state is invalid: a script parameter is {v}, not a finite number"));
        }
        if p.task.is_empty() || p.task.contains('\0') {
            return Err("the state is invalid: it names no task script".into());
        }
        Ok(())
    }
}

/// The FMU variable that sets an option the planner refused.
fn variable_hint(e: &cotopp::plan::PlanError) -> &'static str {
    use cotopp::plan::{PlanError, PlanOption};
    match e {
        PlanError::Option(o) => match o.option() {
            PlanOption::Grid => " (parameter gridPoints)",
            PlanOption::TorqueScale => " (parameter torqueScale)",
            PlanOption::Solver => " (parameter solver = \"reachability\")",
            PlanOption::VelocityScale => " (parameter velocityScale)",
            PlanOption::AccelerationScale => " (parameter accelerationScale)",
            PlanOption::SampleInterval => "",
        },
        _ => "",
    }
}
