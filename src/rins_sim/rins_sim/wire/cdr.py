"""The one CDR engine of rins: byte layouts of serialized messages, columnar codecs.

Pure (numpy; no rclpy): the bag reader and writer decode and encode whole columns with it,
and the live nodes' fixed-layout codecs (:class:`rins_sim.ros.convert.FixedCdr`) take their
field offsets from the same walk (:func:`fielddefs_of_message` describes an rclpy message
object in the type-store form the walker reads).

Columnar CDR: decode and encode many messages of one type at once with numpy.

A stream of messages of one type whose strings and sequences have the same lengths in every
message (an IMU's ``frame_id`` does not change, an encoder always has the same axes) has the
same byte layout in every message: each field sits at the same offset. :func:`layout_of`
walks one serialized message (XCDR1, little endian, as ROS 2 middlewares write it) along the
type's definition and records the offset of every primitive field and of every length
prefix. Messages whose size and length prefixes equal the layout's are then decoded as
columns of a 2-D byte array (:func:`decode`) or encoded from columns into copies of a
template (:func:`encode`), tens of nanoseconds per message instead of tens of microseconds
for a message-by-message deserializer. Values are copied bit for bit.

Field paths name nested fields with dots and array elements with brackets:
``header.stamp.sec``, ``angular_velocity.x``, ``axes[1].angle``; a fixed array of
primitives is one field of shape ``(n,)`` (``orientation_covariance``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from rosbags.interfaces import Nodetype

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: Size of the CDR encapsulation header (representation id and options).
HEADER_SIZE = 4
#: Encapsulation header of little-endian plain CDR (``CDR_LE``).
CDR_LE = b"\x00\x01"

_PRIMITIVE_DTYPES: dict[str, str] = {
    "bool": "u1", "byte": "u1", "char": "u1", "octet": "u1", "int8": "i1", "uint8": "u1",
    "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4", "int64": "<i8",
    "uint64": "<u8", "float32": "<f4", "float64": "<f8",
}


class LayoutError(ValueError):
    """A message cannot be laid out (unsupported type, or bytes that do not fit it)."""


@dataclass(frozen=True)
class Field:
    """One primitive field (or fixed array of primitives) of a layout.

    Attributes
    ----------
    offset : int
        Byte offset in the serialized message (encapsulation header included).
    dtype : numpy.dtype
        Little-endian element type.
    shape : tuple of int
        ``()`` for a scalar, ``(n,)`` for a fixed array or a sequence of primitives.
    """

    offset: int
    dtype: np.dtype
    shape: tuple[int, ...]

    @property
    def nbytes(self) -> int:
        """Bytes the field takes."""
        return int(self.dtype.itemsize * int(np.prod(self.shape, dtype=np.int64)))


@dataclass(frozen=True)
class Layout:
    """Byte layout of a message type for given string and sequence lengths.

    Attributes
    ----------
    msgtype : str
        ``pkg/msg/Type``.
    size : int
        Serialized size [bytes], encapsulation header included.
    fields : dict of str to Field
        Primitive fields by path.
    lengths : tuple of (int, int)
        ``(offset, value)`` of every uint32 length prefix (strings: bytes with the NUL;
        sequences: element count). Messages of the same size with the same prefixes have
        this layout.
    spans : tuple of (int, int)
        ``[start, end)`` of every byte that carries data (header, fields, prefixes, string
        bytes); the bytes in between are alignment padding, whose content is undefined.
    """

    msgtype: str
    size: int
    fields: dict[str, Field]
    lengths: tuple[tuple[int, int], ...]
    spans: tuple[tuple[int, int], ...] = ()

    def matches(self, data: bytes | memoryview) -> bool:
        """Tell whether one serialized message has this layout."""
        if len(data) != self.size or bytes(data[:2]) != CDR_LE:
            return False
        mv = memoryview(data)
        return all(int.from_bytes(mv[o:o + 4], "little") == v for o, v in self.lengths)

    def matching_rows(self, blob: NDArray[np.uint8]) -> NDArray[np.bool_]:
        """Which rows of a ``(n, size)`` byte array have this layout (header, prefixes)."""
        ok = (blob[:, 0] == CDR_LE[0]) & (blob[:, 1] == CDR_LE[1])
        for offset, value in self.lengths:
            col = np.ascontiguousarray(blob[:, offset:offset + 4]).view("<u4")[:, 0]
            ok &= col == value
        return ok


def _align(pos: int, size: int) -> int:
    rel = pos - HEADER_SIZE
    return HEADER_SIZE + (rel + size - 1) // size * size


class _Walker:
    def __init__(self, fielddefs: Mapping[str, Any], data: bytes | memoryview) -> None:
        self.fielddefs = fielddefs
        self.data = memoryview(data)
        self.pos = HEADER_SIZE
        self.fields: dict[str, Field] = {}
        self.lengths: list[tuple[int, int]] = []
        self.spans: list[tuple[int, int]] = [(0, HEADER_SIZE)]

    def u32(self) -> int:
        self.pos = _align(self.pos, 4)
        if self.pos + 4 > len(self.data):
            raise LayoutError("message ends inside a length prefix")
        value = int.from_bytes(self.data[self.pos:self.pos + 4], "little")
        self.lengths.append((self.pos, value))
        self.spans.append((self.pos, self.pos + 4))
        self.pos += 4
        return value

    def primitive(self, path: str, typename: str, count: int | None) -> None:
        if typename not in _PRIMITIVE_DTYPES:
            raise LayoutError(f"{path}: type {typename} is not supported")
        dtype = np.dtype(_PRIMITIVE_DTYPES[typename])
        if count == 0:
            return
        self.pos = _align(self.pos, dtype.itemsize)
        shape = () if count is None else (count,)
        field = Field(self.pos, dtype, shape)
        self.fields[path] = field
        self.spans.append((self.pos, self.pos + field.nbytes))
        self.pos += field.nbytes

    def string(self) -> None:
        length = self.u32()
        self.spans.append((self.pos, self.pos + length))
        self.pos += length

    def node(self, path: str, desc: tuple) -> None:
        kind, spec = desc
        if kind == Nodetype.BASE:
            typename = spec[0]
            if typename == "string":
                self.string()
            else:
                self.primitive(path, typename, None)
        elif kind == Nodetype.NAME:
            self.message(path, spec)
        elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            sub, n = spec
            if kind == Nodetype.SEQUENCE:
                n = self.u32()
            if sub[0] == Nodetype.BASE and sub[1][0] != "string":
                self.primitive(path, sub[1][0], n)
            else:
                for i in range(n):
                    self.node(f"{path}[{i}]", sub)
        else:  # pragma: no cover - rosbags has no other node types
            raise LayoutError(f"{path}: unsupported node type {kind}")

    def message(self, prefix: str, msgtype: str) -> None:
        try:
            _, fields = self.fielddefs[msgtype]
        except KeyError:
            raise LayoutError(f"unknown message type {msgtype}") from None
        for name, desc in fields:
            self.node(f"{prefix}.{name}" if prefix else name, desc)


def layout_of(store: Typestore | Mapping[str, Any], msgtype: str,
              data: bytes | memoryview) -> Layout:
    """Lay out one serialized message.

    Parameters
    ----------
    store : Typestore or mapping
        Knows ``msgtype`` and its nested types: a rosbags type store, or its ``fielddefs``
        form (``msgtype -> (consts, [(name, (nodetype, spec)), ...])``, e.g. from
        :func:`fielddefs_of_message`).
    msgtype : str
    data : bytes
        One CDR-serialized message (encapsulation header included), little endian.

    Returns
    -------
    Layout

    Raises
    ------
    LayoutError
        If the message is big endian, uses an unsupported type (``wstring``), or its bytes
        do not fit the definition.
    """
    if bytes(data[:2]) != CDR_LE:
        raise LayoutError(f"{msgtype}: not little-endian plain CDR (header {bytes(data[:4])!r})")
    walker = _Walker(getattr(store, "fielddefs", store), data)
    walker.message("", msgtype)
    size = len(data)
    # Writers may pad the payload (to a multiple of 4 or 8 bytes); more than that, or less
    # than the definition needs, means the bytes are not of this type.
    if not walker.pos <= size < walker.pos + 8:
        raise LayoutError(f"{msgtype}: {size} bytes, the definition needs {walker.pos}")
    return Layout(msgtype, size, walker.fields, tuple(walker.lengths), tuple(walker.spans))


def stack(messages: list[bytes] | list[memoryview], size: int) -> NDArray[np.uint8]:
    """Join messages of equal size into a ``(n, size)`` byte array."""
    flat = np.frombuffer(b"".join(messages), dtype=np.uint8)
    return flat.reshape(len(messages), size)


def decode(layout: Layout, blob: NDArray[np.uint8], paths: list[str] | None = None
           ) -> dict[str, np.ndarray]:
    """Decode columns of messages that all have ``layout``.

    Parameters
    ----------
    layout : Layout
    blob : ndarray of uint8, shape (n, layout.size)
        The messages, one per row (:func:`stack`).
    paths : list of str, optional
        Fields to decode; default all.

    Returns
    -------
    dict of str to ndarray
        Each field as an array of shape ``(n,) + field.shape``, native byte order.

    Raises
    ------
    KeyError
        If a path is not a field of the layout.
    """
    n = blob.shape[0]
    out: dict[str, np.ndarray] = {}
    for path in layout.fields if paths is None else paths:
        f = layout.fields[path]
        cols = np.ascontiguousarray(blob[:, f.offset:f.offset + f.nbytes])
        out[path] = cols.view(f.dtype).reshape((n, *f.shape)).astype(f.dtype.newbyteorder("="))
    return out


def encode(layout: Layout, template: bytes, columns: Mapping[str, np.ndarray]
           ) -> NDArray[np.uint8]:
    """Serialize many messages: copies of a template with some fields replaced.

    Parameters
    ----------
    layout : Layout
        Layout of ``template``.
    template : bytes
        One serialized message; every field not in ``columns`` keeps its value.
    columns : mapping of str to ndarray
        Field path -> values of shape ``(n,) + field.shape`` (cast to the field's type).

    Returns
    -------
    ndarray of uint8, shape (n, layout.size)
        One message per row (``bytes(row)`` or ``row.tobytes()`` to write it).

    Raises
    ------
    ValueError
        If the columns have different lengths or wrong shapes.
    """
    lengths = {len(np.asarray(v)) for v in columns.values()}
    if len(lengths) != 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    (n,) = lengths
    blob = np.tile(np.frombuffer(template, dtype=np.uint8), (n, 1))
    for path, values in columns.items():
        f = layout.fields[path]
        arr = np.asarray(values).astype(f.dtype, copy=False).reshape((n, *f.shape))
        blob[:, f.offset:f.offset + f.nbytes] = np.ascontiguousarray(arr).view(np.uint8).reshape(
            n, f.nbytes)
    return blob


_RCLPY_PRIMITIVES: dict[str, str] = {
    "boolean": "bool", "octet": "byte", "char": "char", "uint8": "uint8", "int8": "int8",
    "uint16": "uint16", "int16": "int16", "uint32": "uint32", "int32": "int32",
    "uint64": "uint64", "int64": "int64", "float": "float32", "double": "float64",
    "string": "string",
}
"""rosidl field type names (as rclpy reports them) -> the walker's primitive names."""


def fielddefs_of_message(msg: Any) -> tuple[str, dict[str, Any]]:
    """The type name and walker field definitions of an rclpy message object.

    Nested types come from the object's own values (a sequence of messages is described
    by its first element; an empty one needs no element type).

    Parameters
    ----------
    msg : rclpy message

    Returns
    -------
    msgtype : str
        ``pkg/msg/Type``.
    fielddefs : dict
        For :func:`layout_of`.
    """
    defs: dict[str, Any] = {}

    def typename(obj: Any) -> str:
        mod = type(obj).__module__.split(".")  # pkg.msg._type
        return f"{mod[0]}/msg/{type(obj).__name__}"

    def describe(obj: Any) -> str:
        name = typename(obj)
        if name in defs:
            return name
        fields = []
        for field, ftype in obj.get_fields_and_field_types().items():
            fields.append((field, node(ftype, getattr(obj, field))))
        defs[name] = ([], fields)
        return name

    def node(ftype: str, value: Any) -> tuple[Any, Any]:
        if ftype.startswith("sequence<"):
            inner = ftype[len("sequence<"):-1].split(",")[0]
            item = value[0] if len(value) else None
            return (Nodetype.SEQUENCE, (node(inner, item), 0))
        base, _, count = ftype.partition("[")
        if count:
            item = value[0] if len(value) else None
            return (Nodetype.ARRAY, (node(base, item), int(count.rstrip("]"))))
        base = base.split("<=")[0]
        if base in _RCLPY_PRIMITIVES:
            return (Nodetype.BASE, (_RCLPY_PRIMITIVES[base], 0))
        if value is None:  # an element type of an empty sequence: never walked
            return (Nodetype.NAME, base.replace("/", "/msg/", 1))
        return (Nodetype.NAME, describe(value))

    return describe(msg), defs
