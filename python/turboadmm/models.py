"""Small builders for common agents, so that examples and tests need not spell out matrices."""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from ._core import AgentModel


def double_integrator(dt: float = 1.0, dim: int = 2):
    """Exact discretization of p'' = u in `dim` dimensions: (A, B, C) with x = (p, v), u = a."""
    eye, zero = np.eye(dim), np.zeros((dim, dim))
    A = np.block([[eye, dt * eye], [zero, eye]])
    B = np.vstack([0.5 * dt * dt * eye, dt * eye])
    C = np.hstack([eye, zero])
    return A, B, C


def straight_reference(start: Sequence[float], goal: Sequence[float], horizon: int, dt: float = 1.0) -> np.ndarray:
    """(2·dim) × (T+1) double-integrator states moving at constant velocity from start to goal."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    velocity = (goal - start) / (horizon * dt)
    steps = np.linspace(0.0, 1.0, horizon + 1)
    positions = start[:, None] + np.outer(goal - start, steps)
    return np.vstack([positions, np.repeat(velocity[:, None], horizon + 1, axis=1)])


def double_integrator_agent(
    start: Sequence[float],
    goal: Sequence[float],
    horizon: int,
    *,
    dt: float = 1.0,
    name: str = "",
    position_weight: float = 1.0,
    velocity_weight: float = 0.1,
    terminal_factor: float = 10.0,
    input_weight: float = 0.1,
    position_bound: Optional[float] = None,
    velocity_bound: Optional[float] = 2.0,
    acceleration_bound: Optional[float] = 1.0,
) -> AgentModel:
    """A double integrator at rest at `start`, tracking the straight line to `goal` (the
    crossing scenario's agent); a bound of None leaves that quantity unbounded."""
    dim = len(start)
    A, B, C = double_integrator(dt, dim)
    Q = np.diag([position_weight] * dim + [velocity_weight] * dim)
    box = [np.inf if b is None else b for b in (position_bound, velocity_bound)]
    x_max = np.array([box[0]] * dim + [box[1]] * dim)
    u_max = np.full(dim, np.inf if acceleration_bound is None else acceleration_bound)
    reference = straight_reference(start, goal, horizon, dt)
    return AgentModel(name=name, A=A, B=B, C=C, Q=Q, R=input_weight * np.eye(dim), Q_T=terminal_factor * Q,
                      x0=np.concatenate([np.asarray(start, float), np.zeros(dim)]), reference=reference,
                      x_min=-x_max, x_max=x_max, u_min=-u_max, u_max=u_max)
