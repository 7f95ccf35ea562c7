"""Solves from Python: facts about the answer, not only that it runs."""
import numpy as np
import pytest

import turboadmm


def test_turbo_solves_collision_free(crossing4):
    result = turboadmm.solve(crossing4, "turbo")
    assert result.status == turboadmm.Status.Solved and result.solved
    assert result.min_separation.distance >= crossing4.d_safe - 1e-6
    assert result.dynamics_residual < 1e-8 and result.bound_violation < 1e-8
    # The ADMM solvers' default loop: one ADMM run, whose periods are the history entries.
    assert result.outer == turboadmm.OuterLoop.Admm
    assert len(result.history) == result.iterations and len(result.admm) == 1
    assert result.admm[0].iterations == sum(it.qp.iterations for it in result.history)
    assert all(len(info.history) == info.iterations for info in result.admm)
    assert result.problem.num_agents == 4
    states = result.trajectory.states
    assert len(states) == 4 and states[0].shape == (4, 21)
    np.testing.assert_allclose(states[0][:, 0], crossing4.agents[0].x0)
    assert abs(turboadmm.objective(crossing4, result.trajectory) - result.objective) < 1e-9
    assert "status:           solved" in result.summary()


def test_the_sqp_loop_records_one_admm_solve_per_iteration(crossing4):
    result = turboadmm.solve(crossing4, "turbo", turboadmm.SqpSettings(outer=turboadmm.OuterLoop.Sqp))
    assert result.solved and result.outer == turboadmm.OuterLoop.Sqp
    assert len(result.history) == result.iterations == len(result.admm)
    assert [info.iterations for info in result.admm] == [it.qp.iterations for it in result.history]
    with pytest.raises(turboadmm.InvalidInputError, match="ADMM solver"):
        turboadmm.Solver("osqp", turboadmm.SqpSettings(outer=turboadmm.OuterLoop.Admm))


def test_turbo_and_osqp_agree(crossing4):
    turbo = turboadmm.solve(crossing4, "turbo")
    osqp = turboadmm.solve(crossing4, "osqp")
    assert turbo.solved and osqp.solved and osqp.admm == []
    assert abs(turbo.objective - osqp.objective) <= 1e-3 * abs(osqp.objective)


@pytest.mark.parametrize("backend", ["hotstart", "base", "proxqp", "piqp", "hpipm", "qpoases"])
def test_every_backend_solves_crossing2(backend):
    problem = turboadmm.make_crossing(2, seed=0)
    result = turboadmm.solve(problem, backend)
    reference = turboadmm.solve(problem, "osqp")
    assert result.solved, result.message
    assert result.min_separation.distance >= problem.d_safe - 1e-6
    assert abs(result.objective - reference.objective) <= 1e-3 * abs(reference.objective)


def test_history_off_and_settings_reach_the_solver(crossing4):
    admm = turboadmm.AdmmSettings(record_history=False, eps_abs=1e-5)
    result = turboadmm.solve(crossing4, "turbo", admm=admm)
    assert result.solved and all(info.history == [] for info in result.admm)
    assert all(info.primal_tolerance == pytest.approx(1e-5) for info in result.admm)
    capped = turboadmm.solve(crossing4, "turbo", settings=turboadmm.SqpSettings(
        outer=turboadmm.OuterLoop.Sqp, max_iterations=1))
    assert capped.status == turboadmm.Status.MaxIterations and capped.iterations == 1 and not capped.solved
    loop = turboadmm.SqpSettings(admm_loop=turboadmm.AdmmLoopSettings(max_iterations=25, rest_fallback=False))
    capped = turboadmm.solve(crossing4, "turbo", settings=loop)
    assert capped.status == turboadmm.Status.MaxIterations and capped.admm[0].iterations == 25


def test_far_pair_copies_leave_the_consensus_unless_told_not_to():
    problem = turboadmm.make_crossing(10, seed=0)
    copies = len(problem.pairs) * problem.horizon
    default = turboadmm.solve(problem, "turbo")
    assert default.solved and default.min_separation.distance >= problem.d_safe - 1e-6
    assert default.admm[0].copy_changes > 0 and default.admm[0].active_copies < copies
    every = turboadmm.solve(problem, "turbo", settings=turboadmm.SqpSettings(
        admm_loop=turboadmm.AdmmLoopSettings(pair_leave_distance=float("inf"))))
    info = every.admm[0]
    # Copies never leave; only those whose agents provably cannot meet are out from the start.
    assert every.solved and info.copy_changes == 0
    assert 0 < info.unreachable_copies < copies // 2
    assert info.active_copies == copies - info.unreachable_copies
    kept = turboadmm.solve(problem, "turbo", settings=turboadmm.SqpSettings(
        admm_loop=turboadmm.AdmmLoopSettings(pair_leave_distance=float("inf"), exclude_unreachable_copies=False)))
    assert kept.solved and kept.admm[0].unreachable_copies == 0 and kept.admm[0].active_copies == copies
    with pytest.raises(turboadmm.InvalidInputError, match="pair_leave_distance"):
        turboadmm.Solver("turbo", turboadmm.SqpSettings(
            admm_loop=turboadmm.AdmmLoopSettings(pair_join_distance=1.0, pair_leave_distance=0.5)))


def test_active_set_steps_on_the_maps_replace_qpoases_calls():
    problem = turboadmm.make_crossing(10, seed=0)
    default = turboadmm.solve(problem, "turbo")
    plain = turboadmm.solve(problem, "turbo", admm=turboadmm.AdmmSettings(
        qp=turboadmm.AgentQpOptions(predicted_working_sets=0, dual_active_set=False)))
    steps_only = turboadmm.solve(problem, "turbo", admm=turboadmm.AdmmSettings(
        qp=turboadmm.AgentQpOptions(dual_active_set=False)))
    for r in (default, plain, steps_only):
        assert r.solved and r.min_separation.distance >= problem.d_safe - 1e-6
    # Same certified answers, so the same local optimum; fewer qpOASES iterations with the steps,
    # fewer still with the dual active-set method after them.
    for r in (default, steps_only):
        assert abs(r.objective - plain.objective) <= 1e-6 * abs(plain.objective)
    assert steps_only.admm[0].qp_iterations < plain.admm[0].qp_iterations
    assert default.admm[0].qp_iterations <= steps_only.admm[0].qp_iterations
    assert sum(h.maps_built for h in default.admm[0].history) > 0
    with pytest.raises(turboadmm.InvalidInputError, match="predicted_working_sets"):
        turboadmm.Solver("turbo", admm=turboadmm.AdmmSettings(
            qp=turboadmm.AgentQpOptions(predicted_working_sets=-1)))


def test_the_polish_ends_sooner_at_the_same_optimum():
    problem = turboadmm.make_crossing(6, seed=0)
    plain = turboadmm.solve(problem, "turbo")
    polished = turboadmm.solve(problem, "turbo", turboadmm.SqpSettings(
        admm_loop=turboadmm.AdmmLoopSettings(polish=True)))
    for r in (plain, polished):
        assert r.solved and r.min_separation.distance >= problem.d_safe - 1e-6
        assert r.dynamics_residual < 1e-8 and r.bound_violation < 1e-8
    assert polished.admm[0].polished and polished.admm[0].polish_attempts >= 1
    assert not plain.admm[0].polished
    assert polished.admm[0].iterations < plain.admm[0].iterations
    assert abs(polished.objective - plain.objective) <= 1e-4 * abs(plain.objective)
    with pytest.raises(turboadmm.InvalidInputError, match="polish_rounds"):
        turboadmm.Solver("turbo", turboadmm.SqpSettings(admm_loop=turboadmm.AdmmLoopSettings(polish_rounds=0)))


def test_solver_object_and_initial_guess(crossing4):
    solver = turboadmm.Solver("osqp")
    solver.setup(crossing4)
    first = solver.solve()
    warm = solver.solve(first.trajectory)
    assert first.solved and warm.solved and warm.iterations <= first.iterations
    assert abs(warm.objective - first.objective) <= 1e-3 * first.objective


def test_json_matches_result(crossing4):
    import json

    result = turboadmm.solve(crossing4, "turbo")
    data = json.loads(result.to_json())
    assert data["status"] == "solved" and data["objective"] == result.objective
    assert data["sqp_iterations"] == result.iterations and len(data["trajectories"]) == 4


def test_solver_specs_carry_settings(crossing4):
    loose = turboadmm.solve(crossing4, "osqp:eps_abs=1e-4:eps_rel=0:collision_margin=1e-4")
    tight = turboadmm.solve(crossing4, "osqp")
    assert loose.solved and loose.min_separation.distance >= crossing4.d_safe - 1e-6
    assert tight.objective <= loose.objective <= tight.objective * (1 + 1e-3)  # the margin only costs
    assert "collision_margin" in turboadmm.backend_option_keys("osqp")
    with pytest.raises(turboadmm.InvalidInputError, match=r"unknown option 'eps' \(known: "):
        turboadmm.Solver("osqp:eps=1")
    with pytest.raises(turboadmm.InvalidInputError, match=r"'inf' is not a finite number"):
        turboadmm.Solver("osqp:eps_abs=inf")
    with pytest.raises(turboadmm.InvalidInputError, match=r"osqp is a centralized solver"):
        turboadmm.Solver("osqp", admm=turboadmm.AdmmSettings(threads=2))  # never silently ignored


def test_registry_lists_every_backend_with_its_defaults():
    infos = turboadmm.backend_infos()
    assert [b.name for b in infos] == turboadmm.backend_names()
    for info in infos:
        assert info.description and info.options, info.name
        keys = [o.key for o in info.options]
        assert keys == turboadmm.backend_option_keys(info.name)
        # A spec restating every default builds the same backend as the bare name.
        spec = info.name + "".join(f":{o.key}={o.default}" for o in info.options)
        turboadmm.Solver(spec)
    turbo = turboadmm.backend_info("turbo")
    assert turbo.kind == turboadmm.BackendKind.Admm and str(turbo.kind) == "admm"
    assert float({o.key: o.default for o in turbo.options}["rho"]) == turboadmm.AdmmSettings().rho
    assert turboadmm.backend_info("osqp").availability()
    mosek = turboadmm.backend_info("mosek").availability()
    assert bool(mosek) == (mosek.reason == "")
    with pytest.raises(turboadmm.InvalidInputError, match=r"unknown solver 'gurobi'"):
        turboadmm.backend_info("gurobi")


def test_mosek_without_licence_says_why(crossing4):
    solver = turboadmm.Solver("mosek")
    try:
        solver.setup(crossing4)
    except turboadmm.SolverUnavailableError as e:
        assert e.solver == "mosek" and str(e).startswith("mosek: ")
        assert "licence" in str(e) or "cannot load" in str(e)
    else:  # a licence exists here: then it must solve like the others
        result = solver.solve()
        assert result.solved and result.min_separation.distance >= crossing4.d_safe - 1e-6


def test_warnings_name_ill_conditioned_data():
    problem = turboadmm.make_crossing(2, seed=0)
    assert turboadmm.solve(problem, "osqp").warnings == []
    problem.agents[1].R[0, 0] = 100.0  # condition number 1e11, still positive definite
    problem.agents[1].R[1, 1] = 1e-9
    result = turboadmm.solve(problem, "osqp", settings=turboadmm.SqpSettings(max_iterations=1))
    assert any(w.startswith("agents[1].R: condition number 1.00e+11") for w in result.warnings), result.warnings
    assert "warning:          agents[1].R" in result.summary()


def test_solved_tolerances_and_memory_limit_are_settings():
    settings = turboadmm.SqpSettings(bound_tolerance=1e-5, dynamics_tolerance=1e-5, memory_limit_bytes=1e3)
    with pytest.raises(turboadmm.InvalidInputError, match="memory_limit_bytes"):
        turboadmm.solve(turboadmm.make_crossing(2, seed=0), "osqp", settings=settings)
