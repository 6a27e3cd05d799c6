"""Fixed layouts of ROS 2 CDR messages inside MCAP Message records, as numpy structured dtypes.

A CDR (XCDR1, "plain CDR") message is a 4-byte encapsulation header (``00 01 00 00`` little-endian,
``00 00 00 00`` big-endian) and a body in which every primitive is aligned to its own size,
counted from the start of the body. A ``string`` is a ``uint32`` length (including the NUL) and
the bytes with their NUL. Once the length of every string is known the layout is fixed, so a
whole run of records with the same lengths is one numpy array of one structured dtype: the MCAP
Message record header (opcode, record length, channel, sequence, log and publish time) followed
by the CDR payload. Writing fills such an array column by column; reading views the file's bytes
through it without copying.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from daq.mcapio.msgdef import PRIMITIVE_FORMATS, STRING, Leaf

#: MCAP Message record: opcode u8, record length u64, channel u16, sequence u32, log/publish time u64
RECORD_HEADER = (
    ("opcode", "u1", 0),
    ("record_length", "<u8", 1),
    ("channel_id", "<u2", 9),
    ("sequence", "<u4", 11),
    ("log_time", "<u8", 15),
    ("publish_time", "<u8", 23),
    ("encapsulation", ("u1", (4,)), 31),
)
#: bytes before the CDR payload of a Message record
MESSAGE_PREFIX = 31
#: where the CDR body starts in a Message record
BODY_START = MESSAGE_PREFIX + 4
CDR_LE = (0, 1, 0, 0)
#: suffix of the pseudo-field holding a string's length
LENGTH_SUFFIX = "#length"


def _align(offset: int, size: int) -> int:
    return -(-offset // size) * size


def string_positions(leaves: Sequence[Leaf]) -> list[int]:
    """Indices of the ``string`` leaves.

    Parameters
    ----------
    leaves : sequence of Leaf
        The flattened fields of a message type.

    Returns
    -------
    list of int
        Index in ``leaves`` of each ``string`` leaf, in order.
    """
    return [i for i, leaf in enumerate(leaves) if leaf.type_name == STRING]


def body_fields(
    leaves: Sequence[Leaf], string_lengths: Sequence[int], big_endian: bool = False
) -> tuple[list[tuple[str, object, int]], int]:
    """(name, format, body offset) of every field, and the body size [bytes].

    Parameters
    ----------
    leaves : sequence of Leaf
        The flattened fields of a message type.
    string_lengths : sequence of int
        The CDR length (bytes including the NUL) of each string leaf in turn; leaves after the last
        given length are left out (a prefix layout, to read the next length).
    big_endian : bool, default False
        Byte order of the body.

    Returns
    -------
    fields : list of (str, object, int)
        Name, numpy format and offset from the start of the body [bytes] of each field; a string
        has a ``#length`` pseudo-field before its bytes.
    size : int
        Size of the body laid out so far [bytes].
    """
    order = ">" if big_endian else "<"
    out: list[tuple[str, object, int]] = []
    offset = 0
    strings = iter(string_lengths)
    for leaf in leaves:
        if leaf.type_name == STRING:
            offset = _align(offset, 4)
            out.append((leaf.path + LENGTH_SUFFIX, order + "u4", offset))
            offset += 4
            length = next(strings, None)
            if length is None:
                return out, offset
            if length:
                out.append((leaf.path, f"S{length}", offset))
            offset += length
            continue
        base = PRIMITIVE_FORMATS[leaf.type_name]
        size = int(base[1])
        offset = _align(offset, size)
        fmt: object = order + base if leaf.array_length is None else (order + base, (leaf.array_length,))
        out.append((leaf.path, fmt, offset))
        offset += size * (leaf.array_length or 1)
    return out, offset


def record_dtype(
    leaves: Sequence[Leaf], string_lengths: Sequence[int], big_endian: bool = False, itemsize: int = 0
) -> np.dtype:
    """Structured dtype of a whole Message record.

    Parameters
    ----------
    leaves : sequence of Leaf
        The flattened fields of a message type.
    string_lengths : sequence of int
        The CDR length of each string leaf in turn (:func:`body_fields`).
    big_endian : bool, default False
        Byte order of the body.
    itemsize : int, default 0
        Record size [bytes]; 0 means exactly the layout's size.

    Returns
    -------
    numpy.dtype
        The MCAP record header (:data:`RECORD_HEADER`) and the CDR fields at their offsets.
    """
    return _record_dtype(tuple(leaves), tuple(string_lengths), big_endian, itemsize)


@functools.lru_cache(maxsize=1024)
def _record_dtype(
    leaves: tuple[Leaf, ...], string_lengths: tuple[int, ...], big_endian: bool, itemsize: int
) -> np.dtype:
    fields, body_size = body_fields(leaves, string_lengths, big_endian)
    names = [name for name, _, _ in RECORD_HEADER] + [name for name, _, _ in fields]
    formats = [fmt for _, fmt, _ in RECORD_HEADER] + [fmt for _, fmt, _ in fields]
    offsets = [off for _, _, off in RECORD_HEADER] + [BODY_START + off for _, _, off in fields]
    size = BODY_START + body_size
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": max(size, itemsize)})


def encode_records(
    leaves: Sequence[Leaf],
    columns: dict[str, object],
    strings: Sequence[bytes],
    channel_id: int,
    sequence: np.ndarray,
    t_ns: np.ndarray,
) -> np.ndarray:
    """Message records (little-endian CDR) of ``len(t_ns)`` messages as one uint8 array.

    Parameters
    ----------
    leaves : sequence of Leaf
        The flattened fields of the message type.
    columns : dict of str to array_like
        Each non-string leaf path to an array (or scalar).
    strings : sequence of bytes
        The value of each string leaf, the same for every record.
    channel_id : int
        MCAP channel of the records.
    sequence : numpy.ndarray
        Sequence number of each record.
    t_ns : numpy.ndarray
        Log and publish time of each record [ns].

    Returns
    -------
    numpy.ndarray
        The records' bytes, uint8, one record after the other.
    """
    lengths = [len(s) + 1 for s in strings]
    dtype = record_dtype(leaves, lengths)
    records = np.zeros(len(t_ns), dtype)
    records["opcode"] = 0x05
    records["record_length"] = dtype.itemsize - 9
    records["channel_id"] = channel_id
    records["sequence"] = sequence
    records["log_time"] = t_ns
    records["publish_time"] = t_ns
    records["encapsulation"] = CDR_LE
    for leaf, value in zip((lf for lf in leaves if lf.type_name == STRING), strings, strict=True):
        records[leaf.path + LENGTH_SUFFIX] = len(value) + 1
        records[leaf.path] = value
    for path, value in columns.items():
        records[path] = value
    return records.view(np.uint8).reshape(-1)


def decode_records(
    buffer: np.ndarray, offset: int, count: int, stride: int, leaves: Sequence[Leaf], wanted: set[str]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Columns of ``count`` Message records of ``stride`` bytes each at ``offset`` of ``buffer``.

    Rows are grouped by byte order and string lengths; each group is read through one structured
    view.

    Parameters
    ----------
    buffer : numpy.ndarray
        The bytes holding the records.
    offset : int
        Where the first record starts in ``buffer`` [bytes].
    count : int
        Number of records.
    stride : int
        Size of each record [bytes].
    leaves : sequence of Leaf
        The flattened fields of the message type.
    wanted : set of str
        The leaf paths to read.

    Returns
    -------
    columns : dict of str to numpy.ndarray
        The ``wanted`` leaf paths (strings as ``object`` arrays of ``str``), plus ``log_time`` [ns].
    valid : numpy.ndarray
        Mask of the rows whose layout is consistent (others hold zeros).
    """
    head = np.frombuffer(buffer, record_dtype([], [], itemsize=stride), count, offset)
    encapsulation = head["encapsulation"]
    valid = (encapsulation[:, 0] == 0) & (encapsulation[:, 1] <= 1)
    out: dict[str, np.ndarray] = {"log_time": head["log_time"].astype(np.int64)}
    strings = string_positions(leaves)
    for leaf in leaves:
        if leaf.path in wanted:
            base = object if leaf.type_name == STRING else PRIMITIVE_FORMATS[leaf.type_name]
            shape = (count,) if leaf.array_length is None else (count, leaf.array_length)
            out[leaf.path] = np.zeros(shape, base) if base is not object else np.full(count, "", object)

    def solve(rows: np.ndarray | slice, lengths: list[int], big_endian: bool) -> None:
        """Fill ``out`` at ``rows`` (a slice when they are all rows: no gather, no scatter)."""
        if record_dtype(leaves, lengths, big_endian).itemsize > stride:
            valid[rows] = False
            return
        view = np.frombuffer(buffer, record_dtype(leaves, lengths, big_endian, stride), count, offset)
        if len(lengths) < len(strings):
            length_field = leaves[strings[len(lengths)]].path + LENGTH_SUFFIX
            next_lengths = view[length_field][rows]
            if next_lengths.size and (next_lengths == next_lengths[0]).all():
                solve(rows, [*lengths, int(next_lengths[0])], big_endian)
                return
            indices = np.arange(count)[rows]
            for length in np.unique(next_lengths):
                solve(indices[next_lengths == length], [*lengths, int(length)], big_endian)
            return
        names = set(view.dtype.names)
        for path, column in out.items():
            if path == "log_time":
                continue
            if column.dtype == object:
                column[rows] = (
                    [v.decode("utf-8", "replace") for v in view[path][rows]] if path in names else ""
                )
            else:
                column[rows] = view[path][rows]

    for big_endian in (False, True):
        same_order = valid & (encapsulation[:, 1] == (0 if big_endian else 1))
        if same_order.all():
            solve(slice(None), [], big_endian)
        elif same_order.any():
            solve(np.flatnonzero(same_order), [], big_endian)
    return out, valid
