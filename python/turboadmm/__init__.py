"""TurboADMM: collision-free trajectories for many agents.

The C++ solver (SQP loop over TurboADMM or a centralized QP backend) seen from Python::

    import turboadmm as ta
    problem = ta.make_crossing(6, seed=0)
    result = ta.solve(problem, "turbo", admm=ta.AdmmSettings(threads=2))
    print(result.status, result.objective, result.min_separation.distance)

Arrays are numpy arrays (float64); C++ InvalidInputError arrives as
turboadmm.InvalidInputError (a ValueError) with the C++ message.
Plots live in turboadmm.plot (matplotlib, no display needed).
"""
from __future__ import annotations

import os
from typing import Callable, Optional, Union

from ._core import (
    AdmmInfo,
    AdmmIterationRecord,
    AdmmLoopSettings,
    AdmmSettings,
    AdmmVariant,
    DualStart,
    ObserverAction,
    ProgressEvent,
    SolveProgress,
    MpcSettings,
    MpcGoalEvent,
    MpcSimulation,
    MpcResult,
    MpcStepRecord,
    MpcSummary,
    BetweenSamples,
    min_separation_between_samples,
    double_integrator_dt,
    replan_free_tails,
    AgentList,
    AgentModel,
    AgentQpForm,
    AgentQpOptions,
    CrossingOptions,
    FamilyOptions,
    InvalidInputError,
    LinearizationOptions,
    Obstacle,
    ObstacleClearance,
    ObstacleShape,
    OuterLoop,
    PairProjection,
    ParseError,
    SolverUnavailableError,
    Problem,
    QpoasesPreset,
    QpSolveInfo,
    Result,
    ScenarioFamily,
    Separation,
    Solver,
    SqpIterationInfo,
    SqpSettings,
    Status,
    Trajectory,
    __version__,
    all_pairs,
    BackendAvailability,
    BackendInfo,
    BackendKind,
    BackendOption,
    backend_info,
    backend_infos,
    backend_names,
    backend_option_keys,
    bound_violation,
    dynamics_residual,
    make_crossing,
    make_scenario,
    mean_terminal_error,
    min_obstacle_clearance,
    min_separation,
    obstacle_distance,
    obstacle_vertices,
    objective,
    read_scenario_json,
    reference_trajectory,
    rest_trajectory,
    rest_witness_failure,
    rollout,
    shift_trajectory,
    scenario_family_names,
    validate,
    write_scenario_json,
)
from . import _core
from . import models
from . import nlp, verify  # verify.verify: independent checks; nlp: IPOPT on the exact problem (casadi)
from .nlp import StationarityGap, stationarity_gap

PathLike = Union[str, "os.PathLike[str]"]


def read_scenario_file(path: PathLike) -> Problem:
    """Reads a scenario JSON file (docs/scenario-format.md); raises ParseError naming file and line."""
    return _core.read_scenario_file(os.fspath(path))


def write_scenario_file(problem: Problem, path: PathLike, name: str = "") -> None:
    """Writes `problem` as a scenario JSON file that `turboadmm solve -s` reads."""
    _core.write_scenario_file(problem, os.fspath(path), name)


def solve(
    problem: Problem,
    backend: str = "turbo",
    settings: Optional[SqpSettings] = None,
    admm: Optional[AdmmSettings] = None,
    initial_guess: Optional[Trajectory] = None,
    observer: Optional[Callable[[SolveProgress], Optional[ObserverAction]]] = None,
) -> Result:
    """Validates, sets up and solves in one call (observer: as Solver.solve's).

    Unlike C++ turboadmm::solve(), invalid input raises InvalidInputError (naming the
    field) instead of returning a result with status InvalidInput.
    """
    solver = Solver(backend, settings or SqpSettings(), admm)
    solver.setup(problem)
    return solver.solve(initial_guess, observer=observer)


__all__ = [name for name in dir() if not name.startswith("_") and name not in ("annotations", "os", "Callable", "Optional", "Union")]
