"""Type stubs of cotopp's native module (crates/python/src)."""

from os import PathLike
from typing import Any, Literal, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

Scalar = float | int | bool | str
Solver = Literal["phase-plane", "reachability"]
LoadSharing = Literal["min-norm", "optimal"]

class Error(Exception):
    """Any error of cotopp."""

class ScriptError(Error):
    """A task script that cannot be loaded (file:line:col: why)."""

class PlanError(Error):
    """A task that cannot be planned, or a plan that failed its audit."""

class SweepError(Error):
    """A sweep that cannot run as given (a bad range, too many points)."""

class Task:
    """A task to plan: robots, placements, object, grasps, path and limits."""

    @property
    def name(self) -> str: ...
    @property
    def arms(self) -> int:
        """How many arms carry the object."""
    @property
    def joints(self) -> list[list[int]]:
        """Per arm, its moving joints' numbers (1-based, chain order)."""
    @property
    def params(self) -> dict[str, Scalar]:
        """The parameters the script read and the values it got."""
    @property
    def defaults(self) -> dict[str, Scalar]:
        """The parameters' defaults in the script."""
    @property
    def script(self) -> str | None:
        """The script the task came from, absolute (None: built in)."""
    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickled as its script's path and the parameters set (loaded again where unpickled)."""

class SwitchPoint(TypedDict):
    s: float
    sd: float
    kind: str

class Saturation(TypedDict):
    limit: str
    """The limit's name, as the CLI prints it ("arm 2 joint 1", "object speed")."""
    arm: int
    """1-based arm (0: a limit of the object's motion)."""
    joint: int
    kind: str
    """torque, grasp-force, velocity, acceleration, object-speed, object-angular-speed, object-acceleration."""
    s_from: float
    s_to: float

class ArmSamples(TypedDict):
    q: npt.NDArray[np.float64]
    """(n, joints) [rad or m]."""
    qd: npt.NDArray[np.float64]
    """(n, joints) [rad/s or m/s]."""
    qdd: npt.NDArray[np.float64]
    """(n, joints) [rad/s² or m/s²]."""
    tau: npt.NDArray[np.float64]
    """(n, joints) feed-forward torques [N m] (forces [N] at prismatic joints)."""
    force: npt.NDArray[np.float64]
    """(n, 3) force the arm applies to the object, world frame [N]."""

class Samples(TypedDict):
    t: npt.NDArray[np.float64]
    """(n,) [s]."""
    s: npt.NDArray[np.float64]
    sd: npt.NDArray[np.float64]
    """(n,) ṡ [1/s]."""
    sdd: npt.NDArray[np.float64]
    """(n,) s̈ [1/s²]."""
    object: npt.NDArray[np.float64]
    """(n, 3) the object's centre of mass, world frame [m]."""
    arms: list[ArmSamples]

class Label(TypedDict):
    arm: int
    joint: int
    kind: str
    limit: float
    """In the quantity's own unit (N m, N, rad/s, rad/s², m/s, rad/s, m/s²)."""

class Constraints(TypedDict):
    s: npt.NDArray[np.float64]
    """(N+1,) the grid."""
    a: npt.NDArray[np.float64]
    """(N+1, K) coefficients of s̈."""
    b: npt.NDArray[np.float64]
    """(N+1, K) coefficients of ṡ²."""
    c: npt.NDArray[np.float64]
    """(N+1, K) terms without s̈ or ṡ."""
    d: npt.NDArray[np.float64]
    """(N+1, K) coefficients of ṡ (viscous friction)."""
    lo: npt.NDArray[np.float64]
    hi: npt.NDArray[np.float64]
    e: npt.NDArray[np.float64]
    """(N+1, K, m) coefficients of the m free internal forces."""
    labels: list[Label]

class Plan:
    """A time-optimal plan that passed its audit. It pickles as the task and options
    it was planned with: unpickling plans again (deterministic, so the same plan)."""

    @property
    def duration(self) -> float:
        """T [s]."""
    @property
    def task(self) -> str: ...
    @property
    def grid(self) -> int:
        """Grid intervals (refined where the solver needed it)."""
    @property
    def note(self) -> str | None:
        """Why the plan was made otherwise than asked, or None."""
    @property
    def switching_points(self) -> list[SwitchPoint]: ...
    @property
    def saturated(self) -> list[Saturation]: ...
    @property
    def peak_grasp_force(self) -> float:
        """The largest force an arm applies to the object [N], at the profile's knots."""
    @property
    def timing(self) -> dict[str, float]:
        """coefficients, solve, total [s]."""
    @property
    def columns(self) -> list[tuple[str, str]]:
        """(name, unit) of the outputs after time, as in the CSV."""
    def sample_times(self, dt: float = 0.001) -> npt.NDArray[np.float64]: ...
    def sample(self, times: npt.ArrayLike | None = None, dt: float = 0.001) -> Samples:
        """The plan at ascending times (default 0, dt, …, T), audited."""
    def outputs(self, times: npt.ArrayLike | None = None, dt: float = 0.001) -> npt.NDArray[np.float64]:
        """(n, 1 + outputs): the CSV's rows, time first."""
    def to_csv(self, path: str | PathLike[str], dt: float = 0.001) -> None:
        """Writes the CLI's --csv file (audited, atomically)."""
    def constraints(self) -> Constraints:
        """lo ≤ a·s̈ + b·ṡ² + c + d·ṡ (+ e·λ) ≤ hi on the plan's grid."""

def load(script: str | PathLike[str], params: dict[str, Scalar] | None = None) -> Task:
    """Loads a task script; params set its param(name, default) values."""

def reference(six_joint: bool = False) -> Task:
    """The built-in reference task (or its six-joint, rigid-grasp variant)."""

def plan(
    task: Task,
    grid: int = 1000,
    solver: Solver = "phase-plane",
    load_sharing: LoadSharing = "min-norm",
    torque_scale: float = 1.0,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    friction: bool | None = None,
) -> Plan:
    """Plans a task; the GIL is released meanwhile."""

def plan_many(
    tasks: Sequence[Task],
    threads: int | None = None,
    return_exceptions: bool = False,
    grid: int = 1000,
    solver: Solver = "phase-plane",
    load_sharing: LoadSharing = "min-norm",
    torque_scale: float = 1.0,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    friction: bool | None = None,
) -> list[Plan | PlanError]:
    """Plans every task in parallel (all cores by default), in order."""

def sweep_points(axes: dict[str, Sequence[Scalar] | str], cap: int = 100000) -> list[dict[str, Scalar]]:
    """Every combination of the axes' values (lists, or "FROM:TO:STEP"), last axis fastest."""

def sweep(
    script: str | PathLike[str],
    axes: dict[str, Sequence[Scalar] | str] | None = None,
    points: Sequence[dict[str, Scalar]] | None = None,
    threads: int | None = None,
    cap: int = 100000,
    csv: str | PathLike[str] | None = None,
    grid: int = 1000,
    solver: Solver = "phase-plane",
    load_sharing: LoadSharing = "min-norm",
    torque_scale: float = 1.0,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    friction: bool | None = None,
) -> list[dict[str, Any]]:
    """One row per point: its parameters, T, error, saturated, peak_grasp_force, plan_time, note;
    with csv, the table of `cotopp sweep --csv` too."""
