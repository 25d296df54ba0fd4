//! The outputs of a plan, in one order, with their names, units and meaning. The
//! CSV header (after `time`), the JSON `columns`, the FMU's Real outputs and their
//! value references are all made from this one list, and [`crate::Plan::write_outputs`]
//! writes in it; nothing else knows where an output sits.

use crate::task::Task;

/// One output: a CSV column, a JSON column, an FMU Real output.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Column {
    /// Structured name, e.g. `arm2.tau[3]` (FMI's structured naming convention).
    pub name: String,
    /// Unit in FMI's notation (`rad/s2`, `N.m`); empty for the dimensionless s.
    pub unit: &'static str,
    /// What it is, in words.
    pub description: String,
}

/// Where one arm's outputs sit: four blocks of `joints` entries each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArmColumns {
    /// Index of the first joint position; velocities, accelerations and torques follow
    /// in blocks of `joints`.
    pub q: usize,
    /// Moving joints of the arm.
    pub joints: usize,
}

impl ArmColumns {
    /// First joint velocity.
    pub fn qd(&self) -> usize {
        self.q + self.joints
    }
    /// First joint acceleration.
    pub fn qdd(&self) -> usize {
        self.q + 2 * self.joints
    }
    /// First joint torque.
    pub fn tau(&self) -> usize {
        self.q + 3 * self.joints
    }
}

/// The outputs of a plan for arms with the given moving joints: s, ṡ, s̈; per arm its
/// joints' q, q̇, q̈, τ; the object's position; per arm the force it applies.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    arms: Vec<ArmColumns>,
    columns: Vec<Column>,
}

/// (name, unit, what) of the per-joint blocks, in output order.
const JOINT_BLOCKS: [(&str, &str, &str); 4] = [
    ("q", "rad", "position"),
    ("qd", "rad/s", "velocity"),
    ("qdd", "rad/s2", "acceleration"),
    ("tau", "N.m", "feed-forward torque"),
];

const AXES: [&str; 3] = ["x", "y", "z"];

impl Layout {
    /// The layout for arms whose moving joints are `arms[a]` (1-based chain numbers,
    /// as the names show them).
    pub fn new(arms: &[Vec<usize>]) -> Self {
        let mut columns = Vec::new();
        let mut push = |name: String, unit: &'static str, description: String| {
            columns.push(Column { name, unit, description });
        };
        push("s".into(), "", "path parameter".into());
        push("sd".into(), "1/s", "path speed ds/dt".into());
        push("sdd".into(), "1/s2", "path acceleration d²s/dt²".into());
        let mut blocks = Vec::new();
        let mut at = 3;
        for (a, joints) in arms.iter().enumerate() {
            blocks.push(ArmColumns { q: at, joints: joints.len() });
            for (q, unit, what) in JOINT_BLOCKS {
                for j in joints {
                    push(format!("arm{}.{q}[{j}]", a + 1), unit, format!("arm {} joint {j} {what}", a + 1));
                }
            }
            at += 4 * joints.len();
        }
        for c in AXES {
            push(format!("object.{c}"), "m", format!("object centre of mass, world {c}"));
        }
        for a in 1..=arms.len() {
            for (i, c) in AXES.iter().enumerate() {
                push(
                    format!("arm{a}.f[{}]", i + 1),
                    "N",
                    format!("force arm {a} applies to the object at its grasp, world {c}"),
                );
            }
        }
        Layout { arms: blocks, columns }
    }

    /// `Layout::new(arms).len()` without building the names (an FMU's hot path asks).
    pub fn len_for(arms: &[Vec<usize>]) -> usize {
        3 + arms.iter().map(|j| 4 * j.len()).sum::<usize>() + 3 + 3 * arms.len()
    }

    /// The layout of `task`'s plans.
    pub fn of(task: &Task) -> Self {
        let arms: Vec<Vec<usize>> =
            task.arms.iter().map(|a| a.robot.active_joints().iter().map(|j| j + 1).collect()).collect();
        Self::new(&arms)
    }

    /// Every output, in order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.columns.len()
    }

    /// Never true: s, ṡ, s̈ and the object are always there.
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// Where arm `a`'s (0-based) joint outputs sit.
    pub fn arm(&self, a: usize) -> ArmColumns {
        self.arms[a]
    }

    /// Index of the object's x (y and z follow).
    pub fn object(&self) -> usize {
        self.arms.last().map_or(3, |b| b.q + 4 * b.joints)
    }

    /// Index of arm `a`'s (0-based) grasp force along world x (y and z follow).
    pub fn force(&self, a: usize) -> usize {
        self.object() + 3 + 3 * a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_name_the_columns_they_point_at() {
        let arms = [vec![1, 2, 3], vec![1, 2, 3, 4, 5, 6]];
        let l = Layout::new(&arms);
        assert_eq!(l.len(), 3 + 4 * 9 + 3 + 2 * 3);
        for arms in [&arms[..], &arms[..1], &[vec![2, 5]][..], &[][..]] {
            assert_eq!(Layout::len_for(arms), Layout::new(arms).len());
        }
        let name = |i: usize| l.columns()[i].name.as_str();
        assert_eq!(name(l.arm(0).q), "arm1.q[1]");
        assert_eq!(name(l.arm(0).tau() + 2), "arm1.tau[3]");
        assert_eq!(name(l.arm(1).qd() + 5), "arm2.qd[6]");
        assert_eq!(name(l.arm(1).qdd()), "arm2.qdd[1]");
        assert_eq!(name(l.object() + 2), "object.z");
        assert_eq!(name(l.force(1) + 1), "arm2.f[2]");
        assert_eq!(l.columns()[l.arm(1).tau()].unit, "N.m");
        let mut names: Vec<&str> = l.columns().iter().map(|c| c.name.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), l.len(), "names are unique");
    }
}
