"""Type hints of the compiled module turboadmm._core (python/src/*.cpp)."""
from typing import Callable, ClassVar, Iterable, Iterator, List, Optional, Sequence, Tuple, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
Array = NDArray[np.float64]

class InvalidInputError(ValueError):
    field: str

class ParseError(InvalidInputError):
    file: str
    line: int

class SolverUnavailableError(RuntimeError):
    solver: str

class AgentModel:
    name: str
    A: Array
    B: Array
    C: Array
    Q: Array
    R: Array
    Q_T: Array
    x_min: Array
    x_max: Array
    u_min: Array
    u_max: Array
    x0: Array
    reference: Array
    radius: Optional[float]  # m; None: the problem's d_safe / 2 (a pair keeps r_i + r_j)
    def __init__(self, *, name: str = "", A: ArrayLike = ..., B: ArrayLike = ..., C: ArrayLike = ...,
                 Q: ArrayLike = ..., R: ArrayLike = ..., Q_T: ArrayLike = ..., x0: ArrayLike = ...,
                 reference: ArrayLike = ..., x_min: ArrayLike = ..., x_max: ArrayLike = ...,
                 u_min: ArrayLike = ..., u_max: ArrayLike = ..., radius: Optional[float] = None) -> None: ...
    @property
    def state_dim(self) -> int: ...
    @property
    def input_dim(self) -> int: ...
    @property
    def position_dim(self) -> int: ...

class AgentList:
    """Edited in place. Changing its length (or assigning problem.agents) while an agent taken
    from it, or a numpy view of one, is still held raises RuntimeError: nothing dangles."""
    def __init__(self, agents: Iterable[AgentModel] = ...) -> None: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[AgentModel]: ...
    @overload
    def __getitem__(self, index: int) -> AgentModel: ...
    @overload
    def __getitem__(self, index: slice) -> "AgentList": ...
    def __setitem__(self, index: int, agent: AgentModel) -> None: ...
    def append(self, agent: AgentModel) -> None: ...
    def extend(self, agents: Iterable[AgentModel]) -> None: ...
    def insert(self, index: int, agent: AgentModel) -> None: ...
    def pop(self, index: int = -1) -> AgentModel: ...
    def clear(self) -> None: ...
    def __delitem__(self, index: int) -> None: ...

class ObstacleShape:
    Sphere: ClassVar["ObstacleShape"]
    Box: ClassVar["ObstacleShape"]
    Polytope: ClassVar["ObstacleShape"]
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class Obstacle:
    """A static obstacle every agent keeps out of by its radius: dist(C x_t, O) >= r_i. The
    fields of the other shapes are empty arrays (radius 0)."""
    name: str
    @staticmethod
    def sphere(center: ArrayLike, radius: float, name: str = "") -> "Obstacle": ...
    @staticmethod
    def box(lower: ArrayLike, upper: ArrayLike, name: str = "") -> "Obstacle": ...
    @staticmethod
    def polytope(normals: ArrayLike, offsets: ArrayLike, name: str = "") -> "Obstacle":
        """{p : normals @ p <= offsets}, one row per face."""
    @staticmethod
    def polygon(vertices: ArrayLike, name: str = "") -> "Obstacle":
        """A convex 2-D polygon: vertices are the columns (2 × count) in order around it; the
        polytope of its edges. InvalidInputError (field 'vertices') otherwise."""
    @property
    def shape(self) -> ObstacleShape: ...
    @property
    def center(self) -> Array: ...
    @property
    def radius(self) -> float: ...
    @property
    def lower(self) -> Array: ...
    @property
    def upper(self) -> Array: ...
    @property
    def normals(self) -> Array: ...
    @property
    def offsets(self) -> Array: ...
    @property
    def dim(self) -> int: ...
    def distance(self, point: ArrayLike) -> float:
        """Signed: negative inside (minus the distance to the boundary)."""
    def vertices(self) -> Array:
        """d × count: a box's corners, a polytope's vertices; none for a sphere."""
    def bounds(self) -> Array:
        """d × 2: lower, upper of an axis-aligned box around it."""

class Problem:
    agents: AgentList
    horizon: int
    d_safe: float
    pairs: List[Tuple[int, int]]
    obstacles: List[Obstacle]  # a copy: assign to change
    def __init__(self, agents: Sequence[AgentModel], horizon: int, d_safe: float,
                 pairs: Optional[Sequence[Tuple[int, int]]] = None,
                 obstacles: Sequence[Obstacle] = ...) -> None: ...
    @property
    def num_agents(self) -> int: ...
    @property
    def position_dim(self) -> int: ...
    def radius(self, i: int) -> float: ...
    def pair_distance(self, i: int, j: int) -> float: ...
    def has_radii(self) -> bool: ...
    def max_pair_distance(self) -> float: ...

def validate(problem: Problem) -> None: ...
def all_pairs(num_agents: int) -> List[Tuple[int, int]]: ...

class Trajectory:
    states: List[Array]
    inputs: List[Array]
    def __init__(self, states: Sequence[ArrayLike], inputs: Sequence[ArrayLike]) -> None: ...
    def __len__(self) -> int: ...

class Separation:
    """The pair and step with the least clearance (distance − required)."""
    @property
    def distance(self) -> float: ...
    @property
    def required(self) -> float: ...
    @property
    def clearance(self) -> float: ...
    @property
    def agent_i(self) -> int: ...
    @property
    def agent_j(self) -> int: ...
    @property
    def step(self) -> int: ...

def reference_trajectory(problem: Problem) -> Trajectory: ...
def rollout(problem: Problem, inputs: Sequence[ArrayLike]) -> Trajectory: ...
def shift_trajectory(problem: Problem, trajectory: Trajectory) -> Trajectory: ...
def objective(problem: Problem, trajectory: Trajectory) -> float: ...
def dynamics_residual(problem: Problem, trajectory: Trajectory) -> float: ...
def bound_violation(problem: Problem, trajectory: Trajectory) -> float: ...
def min_separation(problem: Problem, trajectory: Trajectory) -> Separation: ...
def mean_terminal_error(problem: Problem, trajectory: Trajectory) -> float: ...

class ObstacleClearance:
    """The agent, obstacle and step with the least clearance = distance − required (its radius);
    clearance inf and indices −1 without obstacles."""
    @property
    def clearance(self) -> float: ...
    @property
    def distance(self) -> float: ...
    @property
    def required(self) -> float: ...
    @property
    def agent(self) -> int: ...
    @property
    def obstacle(self) -> int: ...
    @property
    def step(self) -> int: ...

def min_obstacle_clearance(problem: Problem, trajectory: Trajectory) -> ObstacleClearance: ...
def obstacle_distance(obstacle: Obstacle, point: ArrayLike) -> float: ...
def obstacle_vertices(obstacle: Obstacle) -> Array: ...

class CrossingOptions:
    horizon: int
    dt: float
    d_safe: float
    circle_radius: float
    perturbation: float
    position_bound: float
    velocity_bound: float
    acceleration_bound: float
    position_weight: float
    velocity_weight: float
    terminal_factor: float
    input_weight: float
    def __init__(self, **settings: float) -> None: ...

def make_crossing(num_agents: int, seed: int = 0, options: CrossingOptions = ...) -> Problem: ...
class ScenarioFamily:
    Crossing: ClassVar["ScenarioFamily"]
    Swap: ClassVar["ScenarioFamily"]
    Corridor: ClassVar["ScenarioFamily"]
    Grid: ClassVar["ScenarioFamily"]
    Random3d: ClassVar["ScenarioFamily"]
    Hetero: ClassVar["ScenarioFamily"]
    Swaps: ClassVar["ScenarioFamily"]
    Swaps3d: ClassVar["ScenarioFamily"]
    Warehouse: ClassVar["ScenarioFamily"]
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class FamilyOptions:
    horizon: int
    dt: float
    d_safe: float
    density: float
    min_start_spacing: float
    def __init__(self, **settings: float) -> None: ...
    def validate(self) -> None: ...

@overload
def make_scenario(family: ScenarioFamily, num_agents: int, seed: int = 0, options: FamilyOptions = ...) -> Problem: ...
@overload
def make_scenario(family: str, num_agents: int, seed: int = 0, options: FamilyOptions = ...) -> Problem: ...
def scenario_family_names() -> List[str]: ...
def rest_trajectory(problem: Problem) -> Trajectory: ...
def rest_witness_failure(problem: Problem) -> str: ...
def read_scenario_json(text: str, source_name: str = "") -> Problem: ...
def read_scenario_file(path: str) -> Problem: ...
def write_scenario_json(problem: Problem, name: str = "") -> str: ...
def write_scenario_file(problem: Problem, path: str, name: str = "") -> None: ...

class Status:
    Unsolved: "Status"
    Solved: "Status"
    Inaccurate: "Status"
    MaxIterations: "Status"
    TimeLimit: "Status"
    Interrupted: "Status"
    PrimalInfeasible: "Status"
    LocallyInfeasible: "Status"
    DualInfeasible: "Status"
    InvalidInput: "Status"
    NumericalFailure: "Status"
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class ObserverAction:
    Continue: "ObserverAction"
    Stop: "ObserverAction"

class ProgressEvent:
    OuterIteration: "ProgressEvent"
    AdmmIterations: "ProgressEvent"

class SolveProgress:
    event: ProgressEvent
    loop: "OuterLoop"
    outer_iteration: int
    admm_iterations: int
    elapsed_s: float
    objective: float
    objective_change: float
    min_separation: float
    min_clearance: float
    max_violation: float
    primal_residual: float
    dual_residual: float
    elastic_weight: float
    iteration: Optional["SqpIterationInfo"]

class DualStart:
    Zero: "DualStart"
    Previous: "DualStart"
    ShiftedPrevious: "DualStart"

class AdmmVariant:
    Base: "AdmmVariant"
    Hotstart: "AdmmVariant"
    Turbo: "AdmmVariant"

class OuterLoop:
    Auto: "OuterLoop"
    Sqp: "OuterLoop"
    Admm: "OuterLoop"

class AdmmLoopSettings:
    relinearize_every: int
    anderson_memory: int
    max_iterations: int
    stationarity_tolerance: float
    stationarity_tolerance_rel: float
    pair_join_distance: float
    pair_leave_distance: float
    exclude_unreachable_copies: bool
    rest_fallback: bool
    polish: bool
    polish_residual: float
    polish_rounds: int
    def __init__(self, **settings: object) -> None: ...
    def validate(self) -> None: ...

class PairProjection:
    HalfSpace: "PairProjection"
    Exact: "PairProjection"

class AgentQpForm:
    Sparse: "AgentQpForm"
    Condensed: "AgentQpForm"

class QpoasesPreset:
    Mpc: "QpoasesPreset"
    Default: "QpoasesPreset"
    Reliable: "QpoasesPreset"

class LinearizationOptions:
    tie_break_distance: float
    def __init__(self, **settings: float) -> None: ...

class SqpSettings:
    outer: OuterLoop
    admm_loop: AdmmLoopSettings
    max_iterations: int
    objective_tolerance: float
    collision_tolerance: float
    linearization: LinearizationOptions
    reference_tie_break: float
    bound_tolerance: float
    dynamics_tolerance: float
    memory_limit_bytes: float
    time_limit_s: float
    observe_every: int
    between_samples: bool
    elastic_weight: float
    elastic_weight_max: float
    elastic_growth: float
    def __init__(self, **settings: object) -> None: ...
    def validate(self) -> None: ...

class AgentQpOptions:
    form: AgentQpForm
    preset: QpoasesPreset
    init_max_iterations: int
    hotstart_max_iterations: int
    working_set_maps: int
    predicted_working_sets: int
    dual_active_set: bool
    def __init__(self, **settings: object) -> None: ...

class AdmmSettings:
    variant: AdmmVariant
    rho: float
    over_relaxation: float
    eps_abs: float
    eps_rel: float
    max_iterations: int
    time_limit_s: float
    threads: int
    projection: PairProjection
    collision_margin: float
    carry_over: bool
    working_set_reuse: bool
    riccati_shortcut: bool
    record_history: bool
    qp: AgentQpOptions
    def __init__(self, **settings: object) -> None: ...
    def margin(self, position_dim: int) -> float: ...
    def validate(self) -> None: ...

class QpSolveInfo:
    status: Status
    solver_status: str
    iterations: int
    setup_time_s: float
    solve_time_s: float
    primal_residual: float
    dual_residual: float
    objective: float
    inner_iterations: int
    hotstart_fallbacks: int

class SqpIterationInfo:
    iteration: int
    objective: float
    objective_change: float
    min_separation: float
    min_clearance: float
    max_violation: float
    tie_breaks: int
    elastic_weight: float
    linearization_clearance: float
    qp: QpSolveInfo
    qp_wall_time_s: float

class AdmmIterationRecord:
    primal_residual: float
    dual_residual: float
    qp_iterations: int
    maps_built: int

class AdmmInfo:
    status: Status
    message: str
    iterations: int
    qp_iterations: int
    hotstart_fallbacks: int
    riccati_solutions: int
    working_set_solutions: int
    carried_over: bool
    primal_residual: float
    dual_residual: float
    primal_tolerance: float
    dual_tolerance: float
    threads: int
    agent_time_s: float
    pair_time_s: float
    residual_time_s: float
    total_time_s: float
    max_shortfall: float
    relinearizations: int
    anderson_rejections: int
    copy_changes: int
    active_copies: int
    unreachable_copies: int
    polish_attempts: int
    polish_rounds: int
    polished: bool
    history: List[AdmmIterationRecord]

class Result:
    status: Status
    solved: bool
    message: str
    backend: str
    trajectory: Trajectory
    iterations: int
    outer: OuterLoop
    objective: float
    min_separation: Separation
    mean_terminal_error: float
    dynamics_residual: float
    bound_violation: float
    warnings: list[str]
    solve_time_s: float
    setup_time_s: float
    qp_time_s: float
    history: List[SqpIterationInfo]
    admm: List[AdmmInfo]
    problem: Problem
    def summary(self) -> str: ...
    def history_table(self) -> str: ...
    def to_json(self, with_trajectories: bool = True) -> str: ...

class Solver:
    def __init__(self, backend: str = "turbo", settings: SqpSettings = ..., admm: Optional[AdmmSettings] = None) -> None: ...
    def setup(self, problem: Problem) -> None: ...
    def update(self, x0: Sequence[ArrayLike] = ..., reference: Sequence[ArrayLike] = ...) -> None: ...
    def solve(
        self,
        initial_guess: Optional[Trajectory] = None,
        duals: DualStart = ...,
        observer: Optional[Callable[["SolveProgress"], Optional["ObserverAction"]]] = None,
    ) -> Result: ...
    @property
    def settings(self) -> SqpSettings: ...
    @property
    def problem(self) -> Problem: ...
    @property
    def outer_loop(self) -> OuterLoop: ...

def backend_names() -> List[str]: ...
def backend_option_keys(solver: str) -> List[str]: ...

class BackendKind:
    Admm: ClassVar[BackendKind]
    Centralized: ClassVar[BackendKind]

class BackendOption:
    key: str
    default: str
    help: str

class BackendAvailability:
    available: bool
    reason: str
    def __bool__(self) -> bool: ...

class BackendInfo:
    name: str
    kind: BackendKind
    description: str
    options: List[BackendOption]
    def availability(self) -> BackendAvailability: ...

def backend_infos() -> List[BackendInfo]: ...
def backend_info(name: str) -> BackendInfo: ...


class MpcSettings:
    def __init__(self, **kwargs: object) -> None: ...
    steps: int
    disturbance: float
    seed: int
    shift_references: bool
    duals: DualStart
    goal_tolerance: float
    first_solve_time_limit_s: float
    admm_iteration_budget: int
    safety_margin: float
    model_mismatch: float
    goal_events: List["MpcGoalEvent"]

class MpcGoalEvent:
    def __init__(self, **kwargs: object) -> None: ...
    step: int
    agent: int
    goal: Array

class MpcStepRecord:
    step: int
    status: Status
    message: str
    fallback: bool
    step_time_s: float
    outer_iterations: int
    admm_iterations: int
    min_separation: float
    min_clearance: float
    between_min_separation: float
    between_min_clearance: float
    plan_min_separation: float
    plan_min_clearance: float

class MpcSummary:
    steps: int
    solved_steps: int
    fallbacks: int
    time_limited_steps: int
    interrupted: bool
    first_step_time_s: float
    median_step_time_s: float
    p99_step_time_s: float
    max_step_time_s: float
    control_rate_hz: float
    collisions: int
    min_separation: float
    min_clearance: float
    collisions_between: int
    min_separation_between: float
    min_clearance_between: float
    between_exact: bool
    goals_reached: int
    agents: int

class MpcResult:
    steps: List[MpcStepRecord]
    executed: Trajectory
    summary: MpcSummary
    def summary_text(self) -> str: ...
    def to_json(self, problem: Problem) -> str: ...

class MpcSimulation:
    def __init__(self, backend: str = "turbo", settings: SqpSettings = ..., mpc: MpcSettings = ...) -> None: ...
    def run(self, problem: Problem, observer: Optional[Callable[[MpcStepRecord], Optional[ObserverAction]]] = None) -> MpcResult: ...
    @property
    def spec(self) -> str: ...

class BetweenSamples:
    closest: Separation
    exact: bool

def min_separation_between_samples(problem: Problem, trajectory: Trajectory, subsamples: int = 10) -> BetweenSamples: ...
def double_integrator_dt(agent: AgentModel) -> float: ...
