"""Inputs for the reliability tests and the campaign: fuzzed CAN frames, serial frames, and an
independent reference classification of CAN frames.

Shared by ``tests/reliability/`` (small counts) and ``bench/reliability_campaign.py`` (large counts).
Everything is drawn from a seeded :class:`numpy.random.Generator`.

The reference classification (:func:`reference_class`) is written from the DBC contract
(``docs/architecture.md``, ``bridge/batch_decode.py``'s docstring), one frame at a time with cantools,
without the vectorised decoder's code: remote, error, 29-bit or DLC > 8 frames are ``malformed``; an
11-bit data frame whose ID the DBC lacks is ``unknown_id``; a DLC other than the message's length is
``wrong_dlc``; a signal whose physical value lies outside the DBC's ``[min, max]`` is ``out_of_range``;
with a :class:`ReferenceJumps` (which needs the frames before), a radar or pickup frame whose
cumulative PulseCount moved faster than the DBC's largest PulseRate is ``implausible_jump``;
everything else is ``decoded``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np
from cantools.database.can import Database, Message

from bridge.dbc import load_database
from bridge.frames import FrameBatch

#: share of each kind of fuzzed frame (they sum to 1)
FRAME_MIX = {
    "valid": 0.35,  # known ID, right DLC, every signal in range (counter jumps included)
    "random_payload": 0.15,  # known ID, right DLC, random bytes (often out of range)
    "out_of_range": 0.10,  # known ID, right DLC, one signal pushed outside its range
    "wrong_dlc": 0.10,  # known ID, DLC 0..8 but not the message's
    "unknown_id": 0.12,  # 11-bit ID the DBC lacks (including IDs above 0x7FF in an 11-bit frame)
    "remote": 0.05,
    "error": 0.05,
    "extended": 0.05,  # 29-bit ID, sometimes numerically equal to a DBC ID
    "dlc_over_8": 0.03,  # DLC 9..15 (a CAN FD length code on a classic bus)
}
DECODED = "decoded"
PULSE_COUNT, PULSE_RATE = "PulseCount", "PulseRate"
_MAX_DLC_CODE = 15
#: relative tolerance on a DBC range when checking a physical value (float rounding of scale * raw)
_RANGE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class _Layout:
    start: int
    length: int
    signed: bool
    raw_min: int
    raw_max: int


def _raw_limits(message: Message) -> list[_Layout]:
    """Per signal: bit position and the raw integer interval whose physical values lie in [min, max]."""
    out = []
    for s in message.signals:
        scale, offset = float(s.conversion.scale), float(s.conversion.offset)
        lo = int(np.ceil((float(s.minimum) - offset) / scale - 1e-6))
        hi = int(np.floor((float(s.maximum) - offset) / scale + 1e-6))
        out.append(_Layout(s.start, s.length, s.is_signed, lo, hi))
    return out


def _pack(layouts: list[_Layout], raws: list[np.ndarray]) -> np.ndarray:
    """Little-endian data words (uint64) holding ``raws`` (two's complement in each field)."""
    word = np.zeros(raws[0].shape, np.uint64)
    for layout, raw in zip(layouts, raws, strict=True):
        field = raw.astype(np.int64) & np.int64((1 << layout.length) - 1)
        word |= field.astype(np.uint64) << np.uint64(layout.start)
    return word


def _words_to_bytes(word: np.ndarray) -> np.ndarray:
    return word.astype("<u8").view(np.uint8).reshape(-1, 8)


class CanFuzzer:
    """Fuzzed :class:`FrameBatch` es on a monotonic clock (mean spacing ``spacing_ns``).

    Valid frames of each message carry a per-message rolling counter that usually steps by 1 and
    sometimes jumps (the loss counter's input), and a cumulative PulseCount (radar, pickup) that
    usually steps by 0-3 pulses and sometimes jumps by 100 or more; other values are drawn uniformly
    inside the DBC ranges.
    """

    def __init__(self, rng: np.random.Generator, spacing_ns: int = 50_000, t0_ns: int = 10**18) -> None:
        self.rng = rng
        self.spacing_ns = spacing_ns
        self.t_ns = t0_ns
        self.db = load_database()
        self.messages = list(self.db.messages)
        self.layouts = {m.frame_id: _raw_limits(m) for m in self.messages}
        self.ids = np.array([m.frame_id for m in self.messages], np.uint32)
        self.lengths = {m.frame_id: m.length for m in self.messages}
        self.counters = dict.fromkeys(self.lengths, 0)
        self.pulses = dict.fromkeys(self.lengths, 0)
        known = set(int(i) for i in self.ids)
        self.unknown_ids = np.array([i for i in range(0x800) if i not in known] + [0x800, 0xFFF, 0x1FFFFFFF])

    def batch(self, n: int) -> FrameBatch:
        """``n`` fuzzed frames, following the previous batch in time."""
        rng = self.rng
        kinds = rng.choice(len(FRAME_MIX), size=n, p=list(FRAME_MIX.values()))
        names = list(FRAME_MIX)
        steps = rng.exponential(self.spacing_ns, n).astype(np.int64) + 1
        t_ns = self.t_ns + np.cumsum(steps)
        self.t_ns = int(t_ns[-1])
        arbitration_id = self.ids[rng.integers(0, self.ids.size, n)].astype(np.uint32)
        dlc = np.array([self.lengths[int(i)] for i in arbitration_id], np.uint8)
        data = rng.integers(0, 256, (n, 8), dtype=np.uint8)
        is_remote = np.zeros(n, bool)
        is_error = np.zeros(n, bool)
        is_extended = np.zeros(n, bool)
        for k, name in enumerate(names):
            rows = np.flatnonzero(kinds == k)
            if rows.size == 0:
                continue
            if name in ("valid", "out_of_range"):
                for frame_id in np.unique(arbitration_id[rows]):
                    sel = rows[arbitration_id[rows] == frame_id]
                    data[sel] = self._in_range(int(frame_id), sel.size, push_out=name == "out_of_range")
            elif name == "wrong_dlc":
                dlc[rows] = (dlc[rows] + rng.integers(1, 9, rows.size)) % 9
            elif name == "unknown_id":
                arbitration_id[rows] = self.unknown_ids[rng.integers(0, self.unknown_ids.size, rows.size)]
                dlc[rows] = rng.integers(0, 9, rows.size)
            elif name == "remote":
                is_remote[rows] = True
            elif name == "error":
                is_error[rows] = True
                dlc[rows] = rng.integers(0, 9, rows.size)
            elif name == "extended":
                is_extended[rows] = True
                random_ids = rng.integers(0, 1 << 29, rows.size).astype(np.uint32)
                arbitration_id[rows] = np.where(rng.random(rows.size) < 0.5, arbitration_id[rows], random_ids)
            elif name == "dlc_over_8":
                dlc[rows] = rng.integers(9, _MAX_DLC_CODE + 1, rows.size)
        data[np.arange(8)[None, :] >= np.minimum(dlc, 8)[:, None]] = 0  # zero-padded past the DLC
        return FrameBatch(t_ns, arbitration_id, is_extended, is_remote, is_error, dlc, data)

    def _in_range(self, frame_id: int, n: int, push_out: bool) -> np.ndarray:
        """``n`` data rows of ``frame_id`` with every signal in range (one pushed out if ``push_out``)."""
        rng = self.rng
        layouts = self.layouts[frame_id]
        raws = [rng.integers(s.raw_min, s.raw_max + 1, n) for s in layouts]
        names = [s.name for s in self.db.get_message_by_frame_id(frame_id).signals]
        jumps = np.where(rng.random(n) < 0.02, rng.integers(2, 40, n), 1)
        counts = (self.counters[frame_id] + np.cumsum(jumps)) % 16
        self.counters[frame_id] = int(counts[-1])
        raws[names.index("Counter")] = counts
        if PULSE_COUNT in names:
            steps = np.where(rng.random(n) < 0.02, rng.integers(100, 60_000, n), rng.integers(0, 4, n))
            pulses = (self.pulses[frame_id] + np.cumsum(steps)) % 65536
            self.pulses[frame_id] = int(pulses[-1])
            raws[names.index(PULSE_COUNT)] = pulses
        if push_out:
            narrow = [
                i
                for i, s in enumerate(layouts)
                if s.raw_min > (-(1 << (s.length - 1)) if s.signed else 0)
                or s.raw_max < ((1 << (s.length - 1)) - 1 if s.signed else (1 << s.length) - 1)
            ]
            if narrow:
                pick = np.array(narrow)[rng.integers(0, len(narrow), n)]
                for i in narrow:
                    s = layouts[i]
                    rows = pick == i
                    top = (1 << (s.length - 1)) - 1 if s.signed else (1 << s.length) - 1
                    bottom = -(1 << (s.length - 1)) if s.signed else 0
                    above = rng.integers(s.raw_max + 1, top + 1, n) if s.raw_max < top else None
                    below = rng.integers(bottom, s.raw_min, n) if s.raw_min > bottom else None
                    choice = (
                        above
                        if below is None
                        else below
                        if above is None
                        else (np.where(rng.random(n) < 0.5, above, below))
                    )
                    raws[i] = np.where(rows, choice, raws[i])
        return _words_to_bytes(_pack(layouts, raws))


def reference_decode(
    db: Database,
    arbitration_id: int,
    is_extended: bool,
    is_remote: bool,
    is_error: bool,
    dlc: int,
    data: bytes,
) -> tuple[str, str | None, dict[str, float] | None]:
    """(class, message name, physical values) of one frame, from the DBC with cantools (see the
    module docstring); name and values are None unless the class is ``decoded``."""
    if is_remote or is_error or is_extended or dlc > 8:
        return "malformed", None, None
    try:
        message = db.get_message_by_frame_id(arbitration_id)
    except KeyError:
        return "unknown_id", None, None
    if dlc != message.length:
        return "wrong_dlc", None, None
    values = message.decode(data[:dlc], decode_choices=False, scaling=True)
    for s in message.signals:
        span = max(abs(float(s.maximum)), abs(float(s.minimum)), 1.0) * _RANGE_TOLERANCE
        if not float(s.minimum) - span <= float(values[s.name]) <= float(s.maximum) + span:
            return "out_of_range", None, None
    return DECODED, message.name, values


def reference_class(db: Database, *frame: object) -> tuple[str, str | None]:
    """(class, message name or None) of one frame: :func:`reference_decode` without the values."""
    kind, name, _ = reference_decode(db, *frame)  # type: ignore[arg-type]
    return kind, name


class ReferenceJumps:
    """The implausible-jump rule, one frame at a time from the contract (``bridge/counters.py``): a
    frame whose PulseCount moved (modulo its wrap; backwards for a frame stamped earlier) by more than
    ``max PulseRate * (|dt| + cycle) + 1`` since the last accepted frame of its message is rejected,
    unless that holds after the rejected frame just before it (the count restarted)."""

    def __init__(self, db: Database) -> None:
        self.limits = {}
        for m in db.messages:
            signals = {s.name: s for s in m.signals}
            if PULSE_COUNT in signals and PULSE_RATE in signals:
                cycle_s = m.cycle_time / 1e3
                self.limits[m.name] = (
                    float(signals[PULSE_RATE].maximum),
                    cycle_s,
                    2 ** signals[PULSE_COUNT].length,
                )
        self.accepted: dict[str, tuple[int, int]] = {}
        self.rejected: dict[str, tuple[int, int]] = {}

    def _fits(self, name: str, before: tuple[int, int] | None, t_ns: int, count: int) -> bool:
        if before is None:
            return False
        rate, cycle_s, wrap = self.limits[name]
        moved = (count - before[1]) % wrap if t_ns >= before[0] else (before[1] - count) % wrap
        return moved <= rate * (abs(t_ns - before[0]) / 1e9 + cycle_s) + 1

    def accept(self, name: str, t_ns: int, count: int) -> bool:
        """Whether the frame of ``name`` at ``t_ns`` with PulseCount ``count`` is plausible."""
        if name not in self.limits:
            return True
        first = name not in self.accepted
        if (
            first
            or self._fits(name, self.accepted[name], t_ns, count)
            or self._fits(name, self.rejected.get(name), t_ns, count)
        ):
            self.accepted[name] = (t_ns, count)
            self.rejected.pop(name, None)
            return True
        self.rejected[name] = (t_ns, count)
        return False


def reference_counts(
    db: Database, frames: FrameBatch, jumps: ReferenceJumps | None = None
) -> tuple[Counter[str], Counter[str]]:
    """Counts per class and decoded frames per message of a batch, by :func:`reference_decode`
    (and ``jumps``, carried from batch to batch, when given)."""
    classes: Counter[str] = Counter()
    per_message: Counter[str] = Counter()
    rows = zip(
        frames.arbitration_id.tolist(),
        frames.is_extended.tolist(),
        frames.is_remote.tolist(),
        frames.is_error.tolist(),
        frames.dlc.tolist(),
        (bytes(row) for row in frames.data),
        strict=True,
    )
    for t_ns, row in zip(frames.t_ns.tolist(), rows, strict=True):
        kind, name, values = reference_decode(db, *row)
        plausible = name is None or jumps is None or jumps.accept(name, t_ns, int(values.get(PULSE_COUNT, 0)))
        if not plausible:
            kind, name = "implausible_jump", None
        classes[kind] += 1
        if name is not None:
            per_message[name] += 1
    return classes, per_message


def serial_inputs(rng: np.random.Generator, valid: list[bytes], n: int) -> list[bytes]:
    """``n`` serial chunks: random bytes, valid frames with bytes replaced/inserted/deleted, valid frames."""
    out = []
    for kind in rng.integers(0, 3, n):
        if kind == 0:
            out.append(rng.integers(0, 256, int(rng.integers(0, 64)), dtype=np.uint8).tobytes())
            continue
        frame = bytearray(valid[int(rng.integers(0, len(valid)))])
        if kind == 1:
            for _ in range(int(rng.integers(1, 5))):
                i = int(rng.integers(0, max(len(frame), 1)))
                op = int(rng.integers(0, 3))
                if op == 0 and frame:
                    frame[i] = int(rng.integers(0, 256))
                elif op == 1:
                    frame.insert(i, int(rng.integers(0, 256)))
                elif frame:
                    del frame[i]
        out.append(bytes(frame))
    return out
