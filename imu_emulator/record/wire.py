"""Message payloads and MCAP message records built a whole channel at a time with numpy.

A message whose fields are all written, every time, has the same length for every sample. A
channel of such messages is then one numpy structured array holding, side by side, constant
bytes (field tags, lengths, constant values) and the data columns: its ``tobytes()`` is the
concatenation of the serialized messages, and ``np.frombuffer`` reads them back without one
Python object per message.

Protobuf wire format (protobuf.dev, "Encoding"): a field is its tag, the varint
``field_number << 3 | wire_type``, then its value; doubles are wire type 1 (8 bytes, little
endian), strings, packed repeated scalars and sub-messages wire type 2 (a varint byte length,
then the bytes), bools and enums wire type 0 (a varint). Parsers accept fields in any order and
explicitly written default values, so these payloads decode with any stock protobuf library.

MCAP message record (mcap.dev specification, "Message"): opcode 0x05, uint64 record length,
uint16 channel id, uint32 sequence, uint64 log_time, uint64 publish_time, then the payload.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

WIRE_VARINT, WIRE_I64, WIRE_LEN, WIRE_I32 = 0, 1, 2, 5
MESSAGE_OPCODE = 0x05
RECORD_PREFIX_BYTES = 9  # opcode (1) + record length (8)
MESSAGE_HEADER_BYTES = 2 + 4 + 8 + 8  # channel id, sequence, log_time, publish_time
_VARINT_MAX_BYTES = 10


def varint(value: int) -> bytes:
    """Base-128 varint of a non-negative integer (least significant group first)."""
    out = bytearray()
    while True:
        group, value = value & 0x7F, value >> 7
        out.append(group | (0x80 if value else 0))
        if not value:
            return bytes(out)


def tag(field_number: int, wire_type: int) -> bytes:
    """Protobuf field tag."""
    return varint(field_number << 3 | wire_type)


def length_delimited(field_number: int, payload: bytes) -> bytes:
    """A complete wire-type-2 field (string, bytes, sub-message) with constant content."""
    return tag(field_number, WIRE_LEN) + varint(len(payload)) + payload


@dataclass(frozen=True)
class Slot:
    """A run of bytes in every row: a data column (``const is None``) or constant bytes."""

    name: str
    dtype: str
    shape: tuple[int, ...] = ()
    const: bytes | None = None


def const(name: str, data: bytes) -> Slot:
    """Constant bytes, the same in every row."""
    return Slot(name, "u1", (len(data),), data)


def double_field(number: int, name: str) -> list[Slot]:
    """Protobuf ``double`` field: tag + 8 bytes."""
    return [const(f"_tag_{name}", tag(number, WIRE_I64)), Slot(name, "<f8")]


def float_field(number: int, name: str) -> list[Slot]:
    """Protobuf ``float`` field: tag + 4 bytes (IEEE binary32)."""
    return [const(f"_tag_{name}", tag(number, WIRE_I32)), Slot(name, "<f4")]


def bool_field(number: int, name: str) -> list[Slot]:
    """Protobuf ``bool`` field written even when false: tag + one varint byte (0 or 1)."""
    return [const(f"_tag_{name}", tag(number, WIRE_VARINT)), Slot(name, "u1")]


def packed_doubles_field(number: int, name: str, count: int) -> list[Slot]:
    """Protobuf ``repeated double`` (packed) of a fixed ``count``; nothing when count is 0."""
    if count == 0:
        return []
    head = tag(number, WIRE_LEN) + varint(8 * count)
    return [const(f"_tag_{name}", head), Slot(name, "<f8", (count,))]


class FixedLayout:
    """The byte layout shared by every row of a fixed-width channel.

    Parameters
    ----------
    segments : the row's segments in byte order (names unique).
    """

    def __init__(self, segments: Sequence[Slot]):
        self.segments = tuple(segments)
        self.dtype = np.dtype([(s.name, s.dtype, s.shape) for s in self.segments])
        self.columns = tuple(s.name for s in self.segments if s.const is None)
        template = np.zeros(1, self.dtype)
        for s in self.segments:
            if s.const is not None:
                template[s.name] = np.frombuffer(s.const, np.uint8)
        self._template = template.view(np.uint8)

    @property
    def itemsize(self) -> int:
        return self.dtype.itemsize

    def __add__(self, other: "FixedLayout") -> "FixedLayout":
        return FixedLayout(self.segments + other.segments)

    def pack(self, n: int, columns: Mapping[str, np.ndarray | int | float]) -> np.ndarray:
        """(n,) structured rows with the constants set and every data column filled.

        ``columns`` maps each data column name to an (n,) / (n, *shape) array or a scalar.
        """
        missing = set(self.columns) - set(columns)
        if missing:
            raise KeyError(f"no data for column(s) {sorted(missing)}")
        rows = np.empty(n, self.dtype)
        rows.view(np.uint8).reshape(n, self.itemsize)[:] = self._template  # the constants
        for name in self.columns:
            rows[name] = columns[name]
        return rows

    def unpack(self, rows: np.ndarray) -> dict[str, np.ndarray] | None:
        """Data columns of (n, itemsize) uint8 rows; None if a constant byte differs (the rows
        were not written in this layout)."""
        if rows.ndim != 2 or rows.shape[1] != self.itemsize:
            return None
        view = np.ascontiguousarray(rows).view(self.dtype)[:, 0]
        for s in self.segments:
            if s.const is not None and not (view[s.name] == np.frombuffer(s.const, np.uint8)).all():
                return None
        return {name: np.ascontiguousarray(view[name]) for name in self.columns}


def message_header(channel_id: int, payload_bytes: int | None) -> FixedLayout:
    """The MCAP message record header; with ``payload_bytes`` None the record length is a data
    column ``record_length`` (variable-width payloads)."""
    opcode = const("_opcode", bytes([MESSAGE_OPCODE]))
    if payload_bytes is None:
        length = Slot("record_length", "<u8")
    else:
        record_length = MESSAGE_HEADER_BYTES + payload_bytes
        length = const("_record_length", record_length.to_bytes(8, "little"))
    return FixedLayout([
        opcode, length,
        const("_channel_id", channel_id.to_bytes(2, "little")),
        Slot("sequence", "<u4"), Slot("log_time", "<u8"), Slot("publish_time", "<u8"),
    ])


def varint_columns(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Varints of (n,) non-negative integers: (n, 10) uint8 bytes, left-aligned, and (n,)
    lengths."""
    v = np.asarray(values).astype(np.uint64)
    out = np.zeros((v.shape[0], _VARINT_MAX_BYTES), np.uint8)
    lengths = np.ones(v.shape[0], np.int64)
    for i in range(_VARINT_MAX_BYTES):
        rest = v >> np.uint64(7)
        more = rest != 0
        out[:, i] = (v & np.uint64(0x7F)).astype(np.uint8) | (more.astype(np.uint8) << 7)
        lengths += more
        v = rest
    return out, lengths


def ragged_concat(pieces: Sequence[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Row-wise concatenation of variable-length byte pieces.

    Each piece is ((n, w) uint8 bytes, (n,) lengths <= w) and contributes its first ``length``
    bytes of each row. Returns the left-packed (n, sum w) bytes and the (n,) total lengths.
    """
    n = pieces[0][0].shape[0]
    out = np.zeros((n, sum(p.shape[1] for p, _ in pieces)), np.uint8)
    offset = np.zeros(n, np.int64)
    row = np.arange(n)[:, None]
    for data, lengths in pieces:
        if n and (offset == offset[0]).all():
            # every row starts this piece at the same column: copy it whole. Bytes past a
            # row's length are overwritten by the next piece or lie past the row's end.
            out[:, offset[0]:offset[0] + data.shape[1]] = data
        else:
            j = np.arange(data.shape[1])
            valid = j < lengths[:, None]
            out[np.broadcast_to(row, data.shape)[valid], (offset[:, None] + j)[valid]] = \
                data[valid]
        offset = offset + lengths
    return out, offset


def fixed_piece(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A piece for :func:`ragged_concat` from (n,) structured or (n, w) uint8 fixed rows."""
    data = rows.view(np.uint8).reshape(rows.shape[0], -1)
    return data, np.full(rows.shape[0], data.shape[1], np.int64)


def ragged_bytes(data: np.ndarray, lengths: np.ndarray) -> bytes:
    """The first ``lengths[k]`` bytes of each row of ``data``, concatenated."""
    return data[np.arange(data.shape[1]) < lengths[:, None]].tobytes()
