//! The FMU's variables, derived from the task's arms and joints. Shared by the
//! packager (modelDescription.xml) and the FMU binary (value references), so the
//! two cannot disagree.

use serde::{Deserialize, Serialize};

/// The layout file in the FMU's resources/: the variables the FMU was packaged with.
pub const LAYOUT_FILE: &str = "cotopp-fmu.json";

/// What the packager records in `resources/cotopp-fmu.json` for the binary.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Layout {
    /// The FMU's GUID ([`Layout::guid_for`]).
    pub guid: String,
    /// Default of the `task` parameter: a script in `resources/`.
    pub task: String,
    /// Per arm, the 1-based chain numbers of its moving joints.
    pub arms: Vec<Vec<usize>>,
    /// modelName of the description.
    pub model_name: String,
    /// The task script's numeric parameters (its `param(..)` calls with a number or
    /// integer default): FMU parameters `params.<name>`, Real after
    /// `accelerationScale`, Integer after `gridPoints`, in the order the script reads them.
    #[serde(default)]
    pub params: Vec<ScriptParam>,
}

/// A numeric parameter of the task script, as an FMU parameter.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ScriptParam {
    /// Its name in the script (the variable is `params.<name>`).
    pub name: String,
    /// The script's default.
    pub default: f64,
    /// An fmi2Integer (the default is an integer) rather than an fmi2Real.
    pub integer: bool,
}

impl ScriptParam {
    /// The variable's name.
    pub fn variable(&self) -> String {
        format!("params.{}", self.name)
    }
}

/// An FMI 2.0 variable type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
    /// fmi2String.
    String,
}

/// One ScalarVariable of modelDescription.xml.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Structured name (`arm1.q[2]`).
    pub name: String,
    /// Its type.
    pub kind: Kind,
    /// Unique within its kind.
    pub vr: u32,
    /// FMI causality (`output`, `parameter`, `calculatedParameter`).
    pub causality: &'static str,
    /// FMI variability (`continuous`, `fixed`, `tunable`).
    pub variability: &'static str,
    /// FMI initial (`exact`, `calculated`), if stated.
    pub initial: Option<&'static str>,
    /// Start value, for parameters.
    pub start: Option<String>,
    /// Unit, for Reals that have one.
    pub unit: Option<&'static str>,
    /// What it is.
    pub description: String,
}

/// Where the Real variables sit: the outputs (value references 0..outputs), then
/// `duration`, `torqueScale`, `startTime`, `velocityScale`, `accelerationScale` and
/// the Real script parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reals {
    /// Number of Real outputs.
    pub outputs: usize,
    /// Value reference of `duration`.
    pub duration: u32,
    /// Value reference of `torqueScale`.
    pub torque_scale: u32,
    /// Value reference of `startTime`.
    pub start_time: u32,
    /// Value reference of `velocityScale`.
    pub velocity_scale: u32,
    /// Value reference of `accelerationScale`.
    pub acceleration_scale: u32,
    /// Value reference of the first Real script parameter (the others follow).
    pub params: u32,
}

/// Value references of the fixed variables (Real outputs come first, 0..n_outputs).
pub mod vr {
    /// Integer `gridPoints`.
    pub const GRID_POINTS: u32 = 0;
    /// Boolean `done`.
    pub const DONE: u32 = 0;
    /// String `task`.
    pub const TASK: u32 = 0;
    /// String `solver`.
    pub const SOLVER: u32 = 1;
    /// String `loadSharing`.
    pub const LOAD_SHARING: u32 = 2;
}

/// Defaults of the tunable-before-initialisation parameters.
pub const DEFAULT_GRID: i32 = 1000;

impl Layout {
    /// The plan's outputs, as [`cotopp::plan::Layout`] lays them out for these arms:
    /// the FMU's Real outputs, value references 0..n in that order.
    pub fn outputs(&self) -> cotopp::plan::Layout {
        cotopp::plan::Layout::new(&self.arms)
    }

    /// Number of Real outputs.
    pub fn real_outputs(&self) -> usize {
        cotopp::plan::Layout::len_for(&self.arms)
    }

    /// Number of Real variables: the outputs, then `duration`, `torqueScale`,
    /// `startTime`, `velocityScale`, `accelerationScale` and the Real script parameters.
    pub fn real_variables(&self) -> usize {
        self.real_outputs() + 5 + self.params.iter().filter(|p| !p.integer).count()
    }

    /// The value reference of script parameter `k` (of [`Layout::params`]) and its kind.
    pub fn param_vr(&self, k: usize) -> (Kind, u32) {
        let p = &self.params[k];
        let before = self.params[..k].iter().filter(|q| q.integer == p.integer).count() as u32;
        if p.integer {
            (Kind::Integer, vr::GRID_POINTS + 1 + before)
        } else {
            (Kind::Real, self.reals().params + before)
        }
    }

    /// The script parameter (index in [`Layout::params`]) with value reference `r` of `kind`.
    pub fn param_at(&self, kind: Kind, r: u32) -> Option<usize> {
        (0..self.params.len()).find(|&k| self.param_vr(k) == (kind, r))
    }

    /// The Real value references, worked out once (an FMU's every get and set reads them).
    pub fn reals(&self) -> Reals {
        let n = self.real_outputs();
        let n32 = n as u32;
        Reals {
            outputs: n,
            duration: n32,
            torque_scale: n32 + 1,
            start_time: n32 + 2,
            velocity_scale: n32 + 3,
            acceleration_scale: n32 + 4,
            params: n32 + 5,
        }
    }

    /// Value reference of `duration` (right after the outputs).
    pub fn vr_duration(&self) -> u32 {
        self.reals().duration
    }
    /// Value reference of `torqueScale`.
    pub fn vr_torque_scale(&self) -> u32 {
        self.reals().torque_scale
    }
    /// Value reference of `startTime`.
    pub fn vr_start_time(&self) -> u32 {
        self.reals().start_time
    }

    /// Every variable, in modelDescription order.
    pub fn variables(&self) -> Vec<Variable> {
        let mut v: Vec<Variable> = self
            .outputs()
            .columns()
            .iter()
            .enumerate()
            .map(|(vr, c)| Variable {
                name: c.name.clone(),
                kind: Kind::Real,
                vr: vr as u32,
                causality: "output",
                variability: "continuous",
                initial: Some("calculated"),
                start: None,
                unit: (!c.unit.is_empty()).then_some(c.unit),
                description: c.description.clone(),
            })
            .collect();
        let n = self.real_outputs() as u32;
        let param = |name: &str, kind, vr, start: String, unit, description: &str| Variable {
            name: name.into(),
            kind,
            vr,
            causality: "parameter",
            variability: "fixed",
            initial: Some("exact"),
            start: Some(start),
            unit,
            description: description.into(),
        };
        v.push(Variable {
            name: "duration".into(),
            kind: Kind::Real,
            vr: n,
            causality: "calculatedParameter",
            variability: "fixed",
            initial: Some("calculated"),
            start: None,
            unit: Some("s"),
            description: "time-optimal travel time T of the planned motion".into(),
        });
        v.push(param("torqueScale", Kind::Real, n + 1, "1".into(), None, "factor on every joint torque limit"));
        v.push(param(
            "startTime",
            Kind::Real,
            n + 2,
            "0".into(),
            Some("s"),
            "when the motion begins; before it the outputs hold the start pose",
        ));
        v.push(param("velocityScale", Kind::Real, n + 3, "1".into(), None, "factor on every joint speed limit"));
        v.push(param(
            "accelerationScale",
            Kind::Real,
            n + 4,
            "1".into(),
            None,
            "factor on every joint acceleration limit",
        ));
        v.push(param(
            "gridPoints",
            Kind::Integer,
            vr::GRID_POINTS,
            DEFAULT_GRID.to_string(),
            None,
            "grid intervals in s",
        ));
        v.push(param(
            "task",
            Kind::String,
            vr::TASK,
            self.task.clone(),
            None,
            "task script: a file in the FMU's resources, or an absolute path",
        ));
        v.push(param(
            "solver",
            Kind::String,
            vr::SOLVER,
            "phase-plane".into(),
            None,
            "time-optimal solver: phase-plane or reachability",
        ));
        v.push(param(
            "loadSharing",
            Kind::String,
            vr::LOAD_SHARING,
            "min-norm".into(),
            None,
            "split of the object's wrench: min-norm (pseudo-inverse) or optimal (internal forces chosen to minimise T)",
        ));
        for (k, p) in self.params.iter().enumerate() {
            let (kind, r) = self.param_vr(k);
            v.push(param(
                &p.variable(),
                kind,
                r,
                format!("{}", p.default),
                None,
                &format!("the task script's parameter '{}' (its default: the script's)", p.name),
            ));
        }
        v.push(Variable {
            name: "done".into(),
            kind: Kind::Boolean,
            vr: vr::DONE,
            causality: "output",
            variability: "discrete",
            initial: Some("calculated"),
            start: None,
            unit: None,
            description: "the motion is complete (the outputs hold the final pose)".into(),
        });
        v
    }

    /// A GUID that changes exactly when the variable list changes (a stable
    /// 128-bit FNV-1a hash of names, kinds, references and causalities).
    pub fn guid_for(arms: &[Vec<usize>], params: &[ScriptParam]) -> String {
        let probe = Layout {
            guid: String::new(),
            task: String::new(),
            arms: arms.to_vec(),
            model_name: String::new(),
            params: params.to_vec(),
        };
        let mut text = String::new();
        for v in probe.variables() {
            text.push_str(&format!("{}|{:?}|{}|{}|{}\n", v.name, v.kind, v.vr, v.causality, v.variability));
        }
        let fnv = |seed: u64| text.bytes().fold(seed, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3));
        let (a, b) = (fnv(0xcbf29ce484222325), fnv(0x84222325cbf29ce4));
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            a >> 32,
            (a >> 16) & 0xffff,
            a & 0xffff,
            b >> 48,
            b & 0xffff_ffff_ffff
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_changes_exactly_when_the_variables_do() {
        let a = Layout::guid_for(&[vec![1, 2, 3], vec![1, 2, 3]], &[]);
        assert_eq!(a, Layout::guid_for(&[vec![1, 2, 3], vec![1, 2, 3]], &[]));
        for other in
            [vec![vec![1, 2, 3]], vec![vec![1, 2, 3], vec![1, 2, 4]], vec![vec![1, 2, 3, 4, 5, 6], vec![1, 2, 3]]]
        {
            assert_ne!(a, Layout::guid_for(&other, &[]), "{other:?}");
        }
        let mass = ScriptParam { name: "mass".into(), default: 1.0, integer: false };
        let with = Layout::guid_for(&[vec![1, 2, 3], vec![1, 2, 3]], std::slice::from_ref(&mass));
        assert_ne!(a, with, "a parameter is a variable");
        let n = ScriptParam { integer: true, ..mass.clone() };
        assert_ne!(with, Layout::guid_for(&[vec![1, 2, 3], vec![1, 2, 3]], &[n]), "its kind too");
        // Its default is not part of the interface.
        let heavier = ScriptParam { default: 2.0, ..mass };
        assert_eq!(with, Layout::guid_for(&[vec![1, 2, 3], vec![1, 2, 3]], &[heavier]));
        assert!(a.starts_with('{') && a.ends_with('}') && a.len() == 38);
    }

    #[test]
    fn value_references_are_unique_per_type() {
        let l = Layout {
            guid: String::new(),
            task: "t.rhai".into(),
            arms: vec![vec![1, 2, 3], vec![1, 2, 3, 4, 5, 6]],
            model_name: "m".into(),
            params: vec![
                ScriptParam { name: "a".into(), default: 1.0, integer: false },
                ScriptParam { name: "n".into(), default: 2.0, integer: true },
                ScriptParam { name: "b".into(), default: 0.5, integer: false },
            ],
        };
        let vars = l.variables();
        for kind in [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String] {
            let mut vrs: Vec<u32> = vars.iter().filter(|v| v.kind == kind).map(|v| v.vr).collect();
            let n = vrs.len();
            vrs.sort();
            vrs.dedup();
            assert_eq!(vrs.len(), n, "{kind:?}");
        }
        assert_eq!(vars.iter().filter(|v| v.causality == "output" && v.kind == Kind::Real).count(), l.real_outputs());
        assert_eq!(l.real_outputs(), 3 + 4 * 9 + 3 + 2 * 3);
        assert_eq!(vars.iter().filter(|v| v.kind == Kind::Real).count(), l.real_variables());
        for k in 0..l.params.len() {
            let (kind, r) = l.param_vr(k);
            assert_eq!(l.param_at(kind, r), Some(k));
            let v = vars.iter().find(|v| v.kind == kind && v.vr == r).unwrap();
            assert_eq!(v.name, l.params[k].variable());
        }
        assert_eq!(l.param_vr(2), (Kind::Real, l.reals().params + 1));
        assert_eq!(l.param_vr(1), (Kind::Integer, vr::GRID_POINTS + 1));
    }
}
