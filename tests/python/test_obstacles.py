"""Static obstacles from Python: the bindings, scenario files, the independent check in numpy
(turboadmm.verify), the NLP baselines' sphere rows and the figures' obstacle layer."""
import itertools
import types

import numpy as np
import pytest
from matplotlib.patches import Circle, Polygon, Rectangle

import turboadmm
from turboadmm import plot
from turboadmm.nlp import solve_baseline, sphere_obstacle_rows, stationarity_gap
from turboadmm.verify import box_distances, polytope_distances, verify

from conftest import REPO
from plot_checks import by_gid, legend_labels


def single_integrators(starts, goals, horizon=10, radius=0.5):
    """2-D single integrators (x = p, u = v, dt = 1) going straight from start to goal."""
    agents = []
    for start, goal in zip(starts, goals):
        line = np.linspace(start, goal, horizon + 1).T
        agents.append(turboadmm.AgentModel(A=np.eye(2), B=np.eye(2), C=np.eye(2), Q=np.eye(2), R=0.1 * np.eye(2),
                                           Q_T=10 * np.eye(2), x0=np.asarray(start, float), reference=line,
                                           radius=radius))
    return agents


def path_trajectory(problem, paths):
    """The trajectory along given positions (2 × (T+1) each) of single integrators: u_t = x_t+1 − x_t."""
    return turboadmm.Trajectory([np.asarray(p, float) for p in paths], [np.diff(p, axis=1) for p in paths])


CRATE = turboadmm.Obstacle.box([-1.0, -1.0], [1.0, 1.0], "crate")


# --- Bindings ---------------------------------------------------------------------------------

def test_constructors_fields_and_geometry():
    ball = turboadmm.Obstacle.sphere([0.0, 3.0], 1.5, "pillar")
    assert str(ball.shape) == "sphere" and ball.shape == turboadmm.ObstacleShape.Sphere
    assert ball.name == "pillar" and ball.radius == 1.5 and ball.dim == 2
    np.testing.assert_array_equal(ball.center, [0.0, 3.0])
    assert ball.distance([3.0, 7.0]) == pytest.approx(5.0 - 1.5)
    assert ball.vertices().shape == (2, 0)
    assert CRATE.distance([3.0, 0.0]) == 2.0 and CRATE.distance([0.0, 0.5]) == -0.5
    corners = {tuple(c) for c in CRATE.vertices().T}
    assert corners == set(itertools.product([-1.0, 1.0], repeat=2))
    np.testing.assert_array_equal(CRATE.bounds(), [[-1, 1], [-1, 1]])
    wedge = turboadmm.Obstacle.polytope([[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]], [2.0, 0.0, 0.0])
    assert str(wedge.shape) == "polytope" and wedge.normals.shape == (3, 2)
    assert {tuple(v) for v in np.round(turboadmm.obstacle_vertices(wedge).T, 12)} == {(0, 0), (2, 0), (0, 2)}
    assert turboadmm.obstacle_distance(wedge, [2.0, 2.0]) == pytest.approx(np.sqrt(2.0))
    assert "Obstacle.sphere(radius=1.5, name='pillar')" == repr(ball)


def test_polygon_from_columns_and_its_errors():
    square = turboadmm.Obstacle.polygon(np.array([[0.0, 2.0, 2.0, 0.0], [0.0, 0.0, 2.0, 2.0]]), "square")
    assert str(square.shape) == "polytope" and square.name == "square"
    np.testing.assert_allclose(np.linalg.norm(square.normals, axis=1), 1.0)
    assert square.distance([1.0, 1.0]) == pytest.approx(-1.0)
    with pytest.raises(turboadmm.InvalidInputError, match="transpose a list of \\[x, y\\] rows") as error:
        turboadmm.Obstacle.polygon([[0, 0], [2, 0], [2, 2], [0, 2]])
    assert error.value.field == "vertices"
    with pytest.raises(turboadmm.InvalidInputError, match="not convex: the polygon turns inward at vertex 2"):
        turboadmm.Obstacle.polygon(np.array([[0.0, 4.0, 1.0, 0.0], [0.0, 0.0, 1.0, 4.0]]))


def test_problem_obstacles_are_a_copy_assigned_to_change():
    problem = turboadmm.Problem(single_integrators([[-5, 0]], [[5, 0]]), horizon=10, d_safe=1.0, obstacles=[CRATE])
    assert [o.name for o in problem.obstacles] == ["crate"]
    problem.obstacles.append(turboadmm.Obstacle.sphere([0.0, 4.0], 1.0))  # a copy: nothing changes
    assert len(problem.obstacles) == 1
    problem.obstacles = problem.obstacles + [turboadmm.Obstacle.sphere([0.0, 4.0], 1.0)]
    assert len(problem.obstacles) == 2 and "2 obstacles" in repr(problem)
    turboadmm.validate(problem)
    problem.obstacles = [turboadmm.Obstacle.sphere([0.0, 4.0], -1.0)]
    with pytest.raises(turboadmm.InvalidInputError) as error:
        turboadmm.validate(problem)
    assert error.value.field == "obstacles[0].radius"
    problem.obstacles = [turboadmm.Obstacle.box([-6.0, -1.0], [-4.0, 1.0], "on the start")]
    with pytest.raises(turboadmm.InvalidInputError, match="starts inside obstacle 0 \\('on the start'\\)"):
        turboadmm.validate(problem)


def test_min_obstacle_clearance_names_agent_obstacle_and_step():
    problem = turboadmm.Problem(single_integrators([[-5, 0], [-5, 4]], [[5, 0], [5, 4]]), horizon=10, d_safe=1.0,
                                obstacles=[turboadmm.Obstacle.sphere([0.0, 6.0], 1.0), CRATE])
    straight = turboadmm.reference_trajectory(problem)
    c = turboadmm.min_obstacle_clearance(problem, straight)
    # Agent 0 passes through the crate's centre at t = 5: depth 1, radius 0.5.
    assert (c.agent, c.obstacle, c.step) == (0, 1, 5)
    assert c.distance == -1.0 and c.required == 0.5 and c.clearance == -1.5
    empty = turboadmm.Problem(single_integrators([[-5, 0]], [[5, 0]]), horizon=10, d_safe=1.0)
    none = turboadmm.min_obstacle_clearance(empty, turboadmm.reference_trajectory(empty))
    assert none.clearance == np.inf and none.agent == -1


def test_the_new_families_from_python():
    warehouse = turboadmm.make_scenario(turboadmm.ScenarioFamily.Warehouse, 8, seed=2)
    assert str(turboadmm.ScenarioFamily.Warehouse) == "warehouse" and warehouse.obstacles
    assert all(str(o.shape) == "box" and o.name.startswith("shelf-") for o in warehouse.obstacles)
    swaps3d = turboadmm.make_scenario("swaps3d", 6, seed=1)
    assert swaps3d.position_dim == 3 and str(turboadmm.ScenarioFamily.Swaps3d) == "swaps3d"


# --- Scenario files -----------------------------------------------------------------------------

def test_scenario_round_trip_keeps_every_obstacle_exactly(tmp_path):
    problem = turboadmm.make_scenario("warehouse", 6, seed=3)
    problem.obstacles = problem.obstacles + [
        turboadmm.Obstacle.sphere([0.1, 1 / 3], np.sqrt(2.0), "pillar"),
        turboadmm.Obstacle.polygon(np.array([[0.3, 1.7, 0.9], [20.0, 20.0, 21.3]]), "ramp")]
    text = turboadmm.write_scenario_json(problem, "wh")
    back = turboadmm.read_scenario_json(text)
    assert len(back.obstacles) == len(problem.obstacles)
    for a, b in zip(problem.obstacles, back.obstacles):
        assert (a.name, str(a.shape), a.radius) == (b.name, str(b.shape), b.radius)
        for field in ("center", "lower", "upper", "normals", "offsets"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert turboadmm.write_scenario_json(back, "wh") == text
    path = tmp_path / "wh.json"
    turboadmm.write_scenario_file(problem, path)
    assert len(turboadmm.read_scenario_file(path).obstacles) == len(problem.obstacles)


def test_the_warehouse_example_loads_and_its_starts_are_clear():
    problem = turboadmm.read_scenario_file(REPO / "examples" / "scenarios" / "warehouse.json")
    assert problem.num_agents == 10 and len(problem.obstacles) == 6
    assert [o.name for o in problem.obstacles] == [f"shelf {r}{c}" for r in "ABC" for c in "12"]
    rest = turboadmm.rest_trajectory(problem)
    check = verify(problem, rest)
    assert check.ok, check.summary()
    assert check.min_obstacle_clearance > 1.0  # every robot starts > 1 m clear of every shelf
    # The aisles between shelves let two robots pass abreast (4 radii).
    shelves = problem.obstacles
    for a, b in itertools.combinations(shelves, 2):
        gap = np.maximum(a.lower - b.upper, b.lower - a.upper).max()
        assert gap >= 4 * 0.4, (a.name, b.name)


# --- verify: the independent obstacle check -----------------------------------------------------

def crossing_the_crate(detour):
    problem = turboadmm.Problem(single_integrators([[-5, 0], [-5, 6]], [[5, 0], [5, 6]]), horizon=10, d_safe=1.0,
                                obstacles=[CRATE])
    x = np.linspace(-5, 5, 11)
    y = np.where(np.abs(x) <= 2, detour, 0.0) if detour else np.zeros(11)
    paths = [np.vstack([x, y]), np.vstack([x, np.full(11, 6.0)])]
    return problem, path_trajectory(problem, paths)


def test_a_trajectory_through_a_box_fails_and_one_around_it_passes():
    problem, through = crossing_the_crate(detour=0.0)
    check = verify(problem, through)
    assert not check.ok
    assert check.failures == ["obstacle: agent 0 at step 5 is -1 m from obstacle 0 ('crate'), 1.5 short of its radius 0.5"]
    assert check.min_obstacle_clearance == -1.5
    problem, around = crossing_the_crate(detour=1.6)  # y = 1.6 over |x| <= 2: 0.6 above the crate
    check = verify(problem, around)
    assert check.ok, check.summary()
    assert check.min_obstacle_clearance == pytest.approx(0.1)
    problem, grazing = crossing_the_crate(detour=1.4)  # 0.4 above: inside the radius by 0.1
    assert verify(problem, grazing).failures[0].startswith("obstacle: agent 0 at step 4 is 0.4 m from obstacle 0")


def test_verify_and_the_cpp_measure_agree():
    problem = turboadmm.make_scenario("warehouse", 6, seed=5)
    rng = np.random.default_rng(1)
    inputs = [rng.normal(scale=0.8, size=(a.input_dim, problem.horizon)) for a in problem.agents]
    trajectory = turboadmm.rollout(problem, inputs)
    ours = verify(problem, trajectory).min_obstacle_clearance
    assert ours == pytest.approx(turboadmm.min_obstacle_clearance(problem, trajectory).clearance, abs=1e-12)


def random_polygon(rng, count=9, scale=2.0):
    """A convex polygon: the hull of random points (its vertices in order)."""
    points = rng.uniform(-scale, scale, size=(count, 2))
    return np.asarray(plot._hull(points)).T


def brute_distance(A, b, point, lower, upper, h):
    """min ‖point − s‖ over the grid points s (spacing h) of the bounding box that lie in {A s ≤ b}."""
    axes = [np.arange(lo, hi + h, h) for lo, hi in zip(lower, upper)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes)).T
    inside = grid[:, (A @ grid <= b[:, None] + 1e-12).all(axis=0)]
    return float(np.linalg.norm(inside - point[:, None], axis=0).min())


def expect_projection_matches_sampling(obstacle, points, h):
    """For every point outside: the exact distance is at most the sampled one (samples lie in the
    polytope) and at least it less 2h (every point of it is within h√d/2 of a sample); the C++
    distance agrees."""
    A, b = obstacle.normals, obstacle.offsets
    V = obstacle.vertices()
    exact = polytope_distances(A, b, points)
    assert (exact > 0).sum() >= points.shape[1] // 2  # most points outside: the projection is tested
    for k in np.flatnonzero(exact > 0):
        brute = brute_distance(A, b, points[:, k], V.min(axis=1), V.max(axis=1), h)
        assert exact[k] - 1e-12 <= brute <= exact[k] + 2 * h, (k, exact[k], brute)
        assert exact[k] == pytest.approx(obstacle.distance(points[:, k]), abs=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_polytope_projection_matches_dense_sampling_in_2d(seed):
    rng = np.random.default_rng(seed)
    polygon = turboadmm.Obstacle.polygon(random_polygon(rng))
    expect_projection_matches_sampling(polygon, rng.uniform(-5, 5, size=(2, 12)), h=0.01)


def test_polytope_projection_matches_dense_sampling_in_3d():
    # The unit cube with one corner cut off by x + y + z <= 2.2: faces, edges and vertices to project on.
    A = np.vstack([np.eye(3), -np.eye(3), [[1.0, 1.0, 1.0]]])
    cut = turboadmm.Obstacle.polytope(A, np.array([1, 1, 1, 0, 0, 0, 2.2]))
    expect_projection_matches_sampling(cut, np.random.default_rng(7).uniform(-1.5, 2.5, size=(3, 16)), h=0.02)


def test_polytope_distances_of_a_box_are_the_box_distances():
    lower, upper = np.array([-1.0, 0.0, 2.0]), np.array([1.0, 3.0, 2.5])
    A = np.vstack([np.eye(3), -np.eye(3)])
    b = np.concatenate([upper, -lower])
    points = np.random.default_rng(3).uniform(-3, 5, size=(3, 200))
    np.testing.assert_allclose(polytope_distances(A, b, points), box_distances(lower, upper, points), atol=1e-12)
    inside = np.array([[0.5], [1.0], [2.2]])
    assert polytope_distances(A, b, inside)[0] == pytest.approx(-0.2)  # 0.2 above the bottom face z = 2


# --- The NLP baselines: spheres kept, others refused ----------------------------------------------

def test_baseline_keeps_sphere_obstacles():
    problem = turboadmm.Problem(single_integrators([[-5, 0.2]], [[5, 0.2]], horizon=12), horizon=12, d_safe=1.0,
                                obstacles=[turboadmm.Obstacle.sphere([0.0, 0.0], 1.0, "post")])
    for agent in problem.agents:
        agent.u_min, agent.u_max = np.full(2, -3.0), np.full(2, 3.0)
    rows = sphere_obstacle_rows(problem)
    assert len(rows) == 1 and rows[0][0] == 0 and rows[0][2] == pytest.approx(1.5 ** 2)
    result = solve_baseline(problem, "ipopt", start="guess")
    assert result.success and result.verified, (result.status, result.failures)
    clearance = turboadmm.min_obstacle_clearance(problem, result.trajectory)
    assert clearance.clearance >= -1e-6  # around the post, not through it (the reference goes through)
    # The stationarity gap's NLP (another formulation of the same problem) keeps it too.
    gap = stationarity_gap(problem, result.trajectory)
    assert gap.success and abs(gap.gap) < 1e-6, gap.status
    check = verify(problem, gap.trajectory)
    assert check.ok and check.min_obstacle_clearance >= -1e-6, check.summary()


def test_baseline_refuses_boxes_with_a_clear_message():
    problem, _ = crossing_the_crate(detour=0.0)
    with pytest.raises(NotImplementedError, match="keep sphere obstacles only: obstacle 0 \\('crate'\\) is a box"):
        solve_baseline(problem, "ipopt", start="guess")


# --- Plots: the obstacle layer ----------------------------------------------------------------

def fake_result(problem, trajectory=None):
    """What data_from_result reads of a turboadmm.Result, without a solve (no solver keeps obstacles yet)."""
    trajectory = trajectory or turboadmm.rest_trajectory(problem)
    return types.SimpleNamespace(problem=problem, trajectory=trajectory, backend="test", status="solved",
                                 min_separation=turboadmm.min_separation(problem, trajectory))


def obstacle_problem_2d():
    wedge = turboadmm.Obstacle.polygon(np.array([[3.0, 5.0, 3.0], [3.0, 3.0, 5.0]]), "wedge")
    obstacles = [CRATE, turboadmm.Obstacle.sphere([0.0, 4.0], 1.0, "pillar"), wedge]
    return turboadmm.Problem(single_integrators([[-5, 0], [5, 6]], [[5, 0], [-5, 6]]), horizon=10, d_safe=1.0,
                             obstacles=obstacles)


def test_obstacles_are_drawn_grey_under_the_paths_and_named():
    problem = obstacle_problem_2d()
    figure = plot.trajectories(fake_result(problem))
    ax = figure.axes[0]
    patches = by_gid(ax, "obstacle", ax.patches)
    assert sorted(patches) == [0, 1, 2]
    crate, pillar, wedge = patches[0], patches[1], patches[2]
    assert isinstance(crate, Rectangle) and crate.get_xy() == (-1.0, -1.0)
    assert (crate.get_width(), crate.get_height()) == (2.0, 2.0)
    assert isinstance(pillar, Circle) and pillar.center == (0.0, 4.0) and pillar.get_radius() == 1.0
    assert isinstance(wedge, Polygon)
    corners = {tuple(np.round(p, 12)) for p in wedge.get_xy()}
    assert corners == {(3.0, 3.0), (5.0, 3.0), (3.0, 5.0)}  # closed: the first point again
    paths = by_gid(ax, "path")
    for patch in patches.values():
        assert patch.get_facecolor()[:3] == pytest.approx((0.78, 0.78, 0.78))
        assert all(patch.get_zorder() < line.get_zorder() for line in paths.values())
    discs = by_gid(ax, "disc", ax.patches)
    assert len(discs) == 2 and all(d.get_radius() == 0.5 for d in discs.values())  # the agents' discs stay
    labels = {t.get_text(): t.get_position() for t in ax.texts if (t.get_gid() or "").startswith("obstacle-label")}
    assert labels == {"crate": (0.0, 0.0), "pillar": (0.0, 4.0), "wedge": (4.0, 4.0)}
    assert "obstacle" in legend_labels(figure, "marker-legend")
    low, high = ax.get_xlim()
    assert low <= -5 and high >= 5  # the view holds the paths and every obstacle


def test_3d_views_draw_each_obstacles_projection():
    problem = turboadmm.make_scenario("swaps3d", 3, seed=0)
    tetra = turboadmm.Obstacle.polytope(np.vstack([-np.eye(3), np.ones((1, 3))]), np.array([-20, -20, -20, 63.0]))
    problem.obstacles = [turboadmm.Obstacle.sphere([30.0, 30.0, 30.0], 2.0, "ball"),
                         turboadmm.Obstacle.box([-40.0, -40.0, -41.0], [-38.0, -37.0, -40.0]), tetra]
    turboadmm.validate(problem)
    figure = plot.trajectories(fake_result(problem))
    top, side = figure.axes
    vertices = tetra.vertices()
    for ax, plane in ((top, [0, 1]), (side, [0, 2])):
        patches = by_gid(ax, "obstacle", ax.patches)
        assert patches[0].get_radius() == 2.0 and patches[0].center == (30.0, 30.0)
        box = patches[1]
        assert box.get_xy() == (-40.0, {1: -40.0, 2: -41.0}[plane[1]])
        assert (box.get_width(), box.get_height()) == (2.0, {1: 3.0, 2: 1.0}[plane[1]])
        # The tetrahedron (20, 20, 20) + corners 3 e_k: its projection is the triangle of three of them.
        hull = {tuple(np.round(p, 9)) for p in patches[2].get_xy()}
        projected = {tuple(np.round(v, 9)) for v in vertices[plane].T}
        assert hull <= projected and len(hull) == 3


def test_json_and_result_give_the_same_obstacles(tmp_path):
    import json

    problem = obstacle_problem_2d()
    result = fake_result(problem)
    cpp = turboadmm.Solver("osqp")  # a real Result's JSON: the obstacles as the CLI writes them
    cpp.setup(problem)
    solved = json.loads(cpp.solve(turboadmm.rest_trajectory(problem)).to_json())
    crate, pillar, wedge = solved["obstacles"]
    assert crate == {"name": "crate", "shape": "box", "lower": [-1.0, -1.0], "upper": [1.0, 1.0],
                     "vertices": [[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]]}
    assert pillar == {"name": "pillar", "shape": "sphere", "center": [0.0, 4.0], "radius": 1.0}
    assert {tuple(np.round(v, 12)) for v in wedge["vertices"]} == {(3.0, 3.0), (5.0, 3.0), (3.0, 5.0)}
    assert len(wedge["normals"]) == len(wedge["offsets"]) == 3
    scenario = json.loads(turboadmm.write_scenario_json(problem))
    from_json = plot.data_from_json(scenario, solved)
    from_result = plot.data_from_result(result)
    assert [o.shape for o in from_json.obstacles] == ["box", "sphere", "polytope"]
    for a, b in zip(from_json.obstacles, from_result.obstacles):
        assert (a.shape, a.name, a.radius) == (b.shape, b.name, b.radius)
        if a.vertices is not None:
            np.testing.assert_array_equal(a.vertices, b.vertices)


def test_mpc_figures_draw_the_obstacles_of_the_json():
    """`turboadmm mpc --json` carries the obstacles (as solve's): the closed-loop figure draws them."""
    problem = obstacle_problem_2d()
    states = [np.repeat(a.x0[:, None], 3, axis=1).T.tolist() for a in problem.agents]
    obstacles = json_obstacles(problem)
    steps = [dict(status="solved", fallback=False, step_time_s=0.01, admm_iterations=5, outer_iterations=1,
                  min_separation=6.0) for _ in range(2)]
    result = {"d_safe": 1.0, "executed": [{"name": a.name, "states": x} for a, x in zip(problem.agents, states)],
              "steps": steps, "summary": {"min_separation": 6.0}, "obstacles": obstacles}
    figure = plot.mpc_trajectories(result)
    patches = by_gid(figure.axes[0], "obstacle", figure.axes[0].patches)
    assert [type(p) for p in patches.values()] == [Rectangle, Circle, Polygon]


def json_obstacles(problem):
    """The obstacles as the C++ report writes them (a Result's JSON)."""
    import json

    solver = turboadmm.Solver("osqp")
    solver.setup(problem)
    return json.loads(solver.solve(turboadmm.rest_trajectory(problem)).to_json())["obstacles"]
