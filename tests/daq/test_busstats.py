"""daq.busstats: snapshot totals against a direct count, frames in and out of time order."""

from __future__ import annotations

import numpy as np
import pytest

from bridge.batch_decode import REJECT_REASONS
from daq.busstats import BusSnapshots


@pytest.mark.parametrize("shuffled", [False, True])
def test_snapshots_count_the_frames_before_each_end(shuffled):
    rng = np.random.default_rng(4)
    t = np.sort(rng.integers(0, 5_000_000_000, 3000))
    status = rng.integers(0, len(REJECT_REASONS) + 1, t.size).astype(np.uint8)
    error = rng.random(t.size) < 0.05
    if shuffled:
        order = rng.permutation(t.size)
        t, status, error = t[order], status[order], error[order]
    snaps = BusSnapshots()
    snaps._t, snaps._status, snaps._error = t, status, error
    ends = [0, 1_000_000_000, 1_000_000_000, 3_000_000_000, int(t.max()) + 1, None]
    for end, got in zip(ends, snaps._snapshots(ends), strict=True):
        before = np.ones(t.size, bool) if end is None else t < end
        assert got.received == int(before.sum())
        assert got.decoded == int((status[before] == 0).sum())
        assert got.rejected == {r: int((status[before] == k).sum()) for k, r in enumerate(REJECT_REASONS, 1)}
        assert got.error_frames == int(error[before].sum())
