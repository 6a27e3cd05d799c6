"""A hand-built kinematic track for the instrument tests: Truth at every 1 ms physics step."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from model.plant.truth import Truth

Signal = float | Callable[[float], float]
STEP_NS = 1_000_000


def _value(signal: Signal, t_s: float) -> float:
    return signal(t_s) if callable(signal) else signal


class Track:
    """Drives instruments with a simple kinematic profile (position and angle integrated per step)."""

    def __init__(self, *instruments: Any, step_ns: int = STEP_NS) -> None:
        self.instruments = instruments
        self.step_ns = step_ns
        self.t_ns = 0
        self.position_m = 0.0
        self.angle_rad = 0.0
        self.started = False

    def run(
        self,
        duration_s: float,
        *,
        speed: Signal = 0.0,
        omega: Signal = 0.0,
        torque: Signal = 0.0,
        read_every: int = 10,
    ) -> list[tuple[int, list[Any]]]:
        """Step for ``duration_s``; every ``read_every`` steps record (t_ns, [instrument.read(t_ns)])."""
        frames = []
        for i in range(round(duration_s * 1e9 / self.step_ns)):
            if self.started:
                self.t_ns += self.step_ns
            t_s = self.t_ns * 1e-9
            v, w = _value(speed, t_s), _value(omega, t_s)
            if self.started:
                self.position_m += v * self.step_ns * 1e-9
                self.angle_rad += w * self.step_ns * 1e-9
            self.started = True
            truth = Truth(
                t_ns=self.t_ns,
                position_m=self.position_m,
                speed_true_mps=v,
                wheel_omega_radps=w,
                wheel_angle_rad=self.angle_rad,
                hub_torque_nm=_value(torque, t_s),
                tractive_force_n=0.0,
                motion_resistance_n=0.0,
                slip=0.0,
                sinkage_m=0.0,
                stuck=False,
                obstacle=False,
            )
            for instrument in self.instruments:
                instrument.update(self.t_ns, truth)
            if (i + 1) % read_every == 0:
                frames.append((self.t_ns, [instrument.read(self.t_ns) for instrument in self.instruments]))
        return frames


@pytest.fixture
def make_track() -> Callable[..., Track]:
    return Track


@pytest.fixture
def window_rates() -> Callable[[list[tuple[int, int, float]], int], list[float]]:
    """Edge rate [1/s] over windows of ``window`` frames, as the logger computes it from the bus.

    Frames are (t_frame_ns, PulseCount, LastEdgeAge); the age is quantised to the DBC's 10 us and
    the count unwrapped modulo 2^16: rate = dCount / dt_edges, t_edge = t_frame - age.
    """

    def rates(frames: list[tuple[int, int, float]], window: int) -> list[float]:
        out = []
        for (t0, n0, a0), (t1, n1, a1) in zip(frames, frames[window:], strict=False):
            edge0 = t0 * 1e-9 - round(a0 / 1e-5) * 1e-5
            edge1 = t1 * 1e-9 - round(a1 / 1e-5) * 1e-5
            out.append(((n1 - n0) % 65536) / (edge1 - edge0))
        return out

    return rates
