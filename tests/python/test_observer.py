"""The observer from Python: called per outer iteration with the figures of the history,
able to stop a solve (status interrupted), and what it raises reaches the caller."""
import pytest

import turboadmm as ta


def test_observer_sees_every_outer_iteration_and_can_stop():
    problem = ta.make_crossing(6, seed=0)
    seen = []

    def watch(p):
        seen.append((p.event, p.outer_iteration, p.objective, p.iteration))

    full = ta.solve(problem, "turbo", observer=watch)
    assert full.solved
    outer = [s for s in seen if s[0] == ta.ProgressEvent.OuterIteration]
    assert [s[1] for s in outer] == [h.iteration for h in full.history]
    assert [s[2] for s in outer] == pytest.approx([h.objective for h in full.history], rel=0, abs=0)
    assert all(s[3] is not None and s[3].iteration == s[1] for s in outer)

    def stop_at_4(p):
        return ta.ObserverAction.Stop if p.outer_iteration == 4 else None

    stopped = ta.solve(problem, "turbo", observer=stop_at_4)
    assert stopped.status == ta.Status.Interrupted
    assert str(stopped.status) == "interrupted"
    assert stopped.iterations == 4
    assert "stopped by the observer" in stopped.message


def test_every_kth_admm_iteration_on_request():
    settings = ta.SqpSettings(observe_every=4)
    events = []
    result = ta.solve(ta.make_crossing(4, seed=1), "turbo", settings=settings,
                      observer=lambda p: events.append((p.event, p.admm_iterations)))
    assert result.solved
    inner = [k for e, k in events if e == ta.ProgressEvent.AdmmIterations]
    assert inner and all(k % 4 == 0 for k in inner)


def test_an_exception_in_the_observer_reaches_the_caller():
    solver = ta.Solver("turbo", ta.SqpSettings(), ta.AdmmSettings(threads=2))
    solver.setup(ta.make_crossing(8, seed=0))

    def fail(p):
        if p.outer_iteration == 2:
            raise KeyError("from the observer")

    with pytest.raises(KeyError, match="from the observer"):
        solver.solve(observer=fail)
    with pytest.raises(TypeError, match="ObserverAction"):
        solver.solve(observer=lambda p: True)
    assert solver.solve().solved  # still usable


def test_sqp_loop_records_admm_info_per_iteration_through_the_observer():
    settings = ta.SqpSettings(outer=ta.OuterLoop.Sqp)
    result = ta.solve(ta.make_crossing(4, seed=2), "turbo", settings=settings)
    assert result.solved
    assert len(result.admm) == len(result.history)
    assert [a.iterations for a in result.admm] == [h.qp.iterations for h in result.history]
