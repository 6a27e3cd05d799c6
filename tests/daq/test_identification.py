"""daq.identification: refits as windows arrive, independent of batching; per station; adequacy;
the same refits made in a worker process, none lost if it dies."""

from __future__ import annotations

import itertools
import os
import signal
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np
import pytest

from daq import identification
from daq.comparison import ModelComparison, SiteSetup
from daq.identification import REFIT_MIN_WINDOWS, LiveIdentification, fitted_curve, statement
from daq.offload import single_worker
from daq.records import WindowBatch
from model.identify import IDENTIFIED, MIN_WINDOWS, traction_model

SITE = SiteSetup(26e3, 0.15, "undrained", 2009, 200.0)
TRUTH = (2.0e4, 0.08)


def _windows(n: int, seed: int = 1) -> WindowBatch:
    rng = np.random.default_rng(seed)
    slip = rng.uniform(0.04, 0.3, n)
    force = traction_model(slip, *TRUTH) + rng.normal(0, 200, n)
    nan = np.full(n, np.nan)
    ones = np.ones(n, bool)
    columns = {name: nan.copy() for name in WindowBatch.column_names()}
    columns.update(
        t_ns=np.arange(1, n + 1, dtype=np.int64) * 100_000_000,
        distance_m=np.linspace(0, 200, n),
        v_true_mps=np.full(n, 3.0),
        slip=slip,
        slip_valid=ones,
        tractive_force_n=force,
        force_valid=ones,
        model_force_n=force * 1.3,
        verdict=np.zeros(n, np.uint8),
        faults=np.zeros(n, np.uint32),
    )
    for name in ("sinkage_ok", "clearance_ok", "pressure_ok", "slip_ok"):
        columns[name] = ones
    return WindowBatch(**columns)


SPLITS = [7, 8, 333, 500, 899, 1500]


def _identification(pool: ProcessPoolExecutor | None = None) -> LiveIdentification:
    c = ModelComparison(SITE)
    return LiveIdentification(c.profile, c.contact, c.reading, slip_sd=0.0, pool=pool)


def _feed(ident: LiveIdentification, w: WindowBatch, splits: list[int]) -> list:
    refits, start = [], 0
    for stop in [*splits, len(w)]:
        refits += ident.add(w.slice(start, stop))
        start = stop
    return refits


def test_refits_and_final_result_do_not_depend_on_batching():
    w = _windows(900)
    a, b = _identification(), _identification()
    refits_a = _feed(a, w, [])
    refits_b = _feed(b, w, [7, 8, 333, 500, 899])
    assert [t for t, _ in refits_a] == [t for t, _ in refits_b]
    assert [f.values for _, f in refits_a] == [f.values for _, f in refits_b]
    assert a.summary() == b.summary()


def test_refit_schedule_is_sparse_and_the_estimate_converges():
    w = _windows(2000)
    ident = _identification()
    refits = _feed(ident, w, [])
    used = [f.windows_used for _, f in refits]
    assert used[0] == MIN_WINDOWS
    assert all(b - a >= REFIT_MIN_WINDOWS for a, b in itertools.pairwise(used))
    assert len(refits) < 20  # 2000 windows, growth by 25 %
    final = ident.summary()["identified"]["parameters"]
    for name, truth in zip(IDENTIFIED, TRUTH, strict=True):
        lo, hi = final[name]["ci95"]
        assert lo <= truth <= hi
        assert final[name]["value"] == pytest.approx(truth, rel=0.05)


def test_summary_by_station_and_adequacy():
    ident = _identification()
    _feed(ident, _windows(1500), [])
    out = ident.summary()
    stations = out["identified_by_station"]
    assert [s["station"] for s in stations] == list(range(15))
    assert sum(s["windows_used"] for s in stations) == 1500
    assert all(set(s["survey"]) == set(IDENTIFIED) for s in stations)
    adequacy = out["adequacy"]
    assert adequacy["variability_pct_survey"] == pytest.approx(30.0, rel=1e-6)  # model = 1.3 x measured
    assert adequacy["variability_pct_fitted"] < 5 and adequacy["follows"] is True
    assert adequacy["windows"] == 1500


def test_invalid_and_slow_windows_are_not_used():
    w = _windows(200)
    w.slip_valid[:50] = False
    w.v_true_mps[50:100] = 0.1
    ident = _identification()
    ident.add(w)
    assert ident.summary()["identified"]["windows_used"] == 100


def test_no_windows_no_numbers():
    out = _identification().summary()
    assert out["identified"]["parameters"] == {}
    assert out["adequacy"]["variability_pct_fitted"] is None
    assert out["adequacy"]["statement"] == "too few windows to fit the model's traction-slip curve"


def test_statement_says_plainly_when_the_model_cannot_follow():
    assert statement(41.26) == "the model's traction-slip shape cannot follow this run: best fit still 41.3 %"
    assert statement(6.0).startswith("the model's traction-slip shape follows this run")


def test_fitted_curve_from_the_summary():
    identified = {
        "parameters": {
            "traction_capacity_n": {"value": 2e4, "unit": "N", "ci95": [1, 2]},
            "shear_slip_scale": {"value": 0.08, "unit": "1", "ci95": [1, 2]},
        }
    }
    slip = np.linspace(0.01, 0.5, 7)
    np.testing.assert_allclose(fitted_curve(slip, identified), traction_model(slip, 2e4, 0.08))
    assert np.isnan(fitted_curve(slip, {"parameters": {}})).all()


def test_windows_still_arrive_while_a_fit_holds_on_to_its_inputs(monkeypatch):
    held = []  # a fit (or a reference cycle of one) that keeps its inputs alive until much later
    real_fit = identification.fit_traction

    def holding_fit(slip, force, *args, **kwargs):
        held.append((slip, force))
        return real_fit(slip, force, *args, **kwargs)

    monkeypatch.setattr(identification, "fit_traction", holding_fit)
    ident = _identification()
    _feed(ident, _windows(400), [50, 100, 200, 300])
    assert len(held) >= 2  # refits happened while earlier inputs were held, and windows kept coming
    assert ident.fit is not None and ident.fit.windows_used == len(held[-1][0])


@pytest.fixture(scope="module")
def pool() -> Iterator[ProcessPoolExecutor]:
    pool = single_worker()
    yield pool
    pool.shutdown()


@pytest.fixture(scope="module")
def made_here() -> tuple[list, dict]:
    """The refits and summary of 2000 windows made in this process."""
    ident = _identification()
    refits = _feed(ident, _windows(2000), SPLITS)
    return refits, ident.summary()


def test_refits_in_a_worker_are_those_made_here(pool, made_here):
    refits, summary = made_here
    assert len(refits) > 4 and all(fit.identified for _, fit in refits)  # every field a number: == exact
    for _ in range(2):  # the second identification on the pool starts its own chain of warm starts
        ident = _identification(pool)
        in_worker = _feed(ident, _windows(2000), SPLITS) + ident.wait()
        assert in_worker == refits  # end times and fits, bit for bit
        assert ident.summary() == summary


def test_landed_refits_come_without_new_windows(pool, made_here):
    ident = _identification(pool)
    returned = _feed(ident, _windows(2000), SPLITS)
    pool.submit(int).result()  # the worker runs its tasks in order: every refit submitted has landed
    assert returned + ident.landed() == made_here[0]
    assert ident.landed() == [] and ident.wait() == []


def test_a_worker_killed_mid_run_loses_no_refit(made_here):
    pool = single_worker()
    try:
        ident = _identification(pool)
        w = _windows(2000)
        refits = ident.add(w.slice(0, 150))  # two refits submitted
        pid = pool.submit(os.getpid).result()
        pool.submit(os.kill, pid, signal.SIGKILL)  # the worker dies after them, before those below
        refits += _feed(ident, w.slice(150, len(w)), [100, 500, 1000]) + ident.wait()
        with pytest.raises(BrokenProcessPool):
            pool.submit(int).result()
    finally:
        pool.shutdown()
    assert refits == made_here[0]
    assert ident.summary() == made_here[1]


def test_a_pool_shut_down_with_refits_due_loses_none(made_here):
    pool = single_worker()
    ident = _identification(pool)
    w = _windows(2000)
    refits = ident.add(w.slice(0, 300))
    pool.shutdown(wait=False, cancel_futures=True)
    refits += _feed(ident, w.slice(300, len(w)), [100, 500, 1000]) + ident.wait()
    assert refits == made_here[0]
    assert ident.summary() == made_here[1]
