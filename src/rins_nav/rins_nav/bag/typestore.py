"""Message types of rins bags: a rosbags typestore with rins_msgs, and full definitions.

The typestore is rosbags' ROS 2 Jazzy store with the ``rins_msgs`` types registered from
their ``.msg`` files. The files are found in the ``rins_msgs`` share directory of the ament
index (the installed package, as on a native install), else in ``src/rins_msgs/msg`` of this
repository.

:func:`message_definition` gives the complete ``ros2msg`` text of a type the way rosbag2
writes it into MCAP schemas (``rosbag2_cpp``'s local message definition source): the type's
own ``.msg`` file verbatim, then each dependency, recursively and once, after a line of 80
``=`` and a ``MSG: pkg/Type`` line. Tools that do not have the package (MCAP viewers,
``ros2 bag info`` on another machine) decode the messages from that text alone.
"""

from __future__ import annotations

import functools
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from rins_sim.errors import BagError

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: The rins_msgs message names.
RINS_MSGS: tuple[str, ...] = ("EncoderAxis", "EncoderReading", "FilterState", "NavError",
                              "NavState")

#: Delimiter line between definitions in a ``ros2msg`` complete definition.
DELIMITER = "=" * 80

_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
# A field type at the start of a line of a .msg file ("pkg/Type[] name", "Type name").
_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_BOUNDED_STRING_RE = re.compile(r"^(w?string)<=\d+$")


def _repo_msg_dir() -> Path | None:
    """``src/rins_msgs/msg`` of the repository this module lives in, if any."""
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "src" / "rins_msgs" / "msg"
        if candidate.is_dir():
            return candidate
    return None


def share_dir(package: str) -> Path | None:
    """The ament share directory of a package, or None when it is not installed.

    Looks through ``AMENT_PREFIX_PATH`` (what ``ament_index_python`` does), without
    importing it.
    """
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if not prefix:
            continue
        marker = Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package
        if marker.is_file():
            return Path(prefix) / "share" / package
    return None


def rins_msg_dir() -> Path:
    """Directory holding the rins_msgs ``.msg`` files.

    Returns
    -------
    Path
        ``<share>/rins_msgs/msg`` of the installed package, else ``src/rins_msgs/msg``.

    Raises
    ------
    BagError
        If neither exists.
    """
    share = share_dir("rins_msgs")
    if share is not None and (share / "msg" / "EncoderReading.msg").is_file():
        return share / "msg"
    repo = _repo_msg_dir()
    if repo is not None:
        return repo
    msg = ("cannot find the rins_msgs message files: rins_msgs is not in the ament index "
           "(AMENT_PREFIX_PATH) and src/rins_msgs/msg is not beside this package")
    raise BagError(msg)


def _msg_file(msgtype: str) -> Path | None:
    """The ``.msg`` file of ``pkg/msg/Type``, from the ament index (rins_msgs: see above)."""
    pkg, _, name = msgtype.partition("/msg/")
    if pkg == "rins_msgs":
        path = rins_msg_dir() / f"{name}.msg"
        return path if path.is_file() else None
    share = share_dir(pkg)
    if share is None:
        return None
    path = share / "msg" / f"{name}.msg"
    return path if path.is_file() else None


@functools.cache
def typestore() -> Typestore:
    """The rosbags ROS 2 Jazzy typestore with the rins_msgs types registered (cached).

    Raises
    ------
    BagError
        If the rins_msgs message files cannot be found.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = rins_msg_dir()
    types = {}
    for name in RINS_MSGS:
        text = (msg_dir / f"{name}.msg").read_text(encoding="utf-8")
        types.update(get_types_from_msg(text, f"rins_msgs/msg/{name}"))
    store.register(types)
    return store


def full_name(name: str, package: str) -> str:
    """``pkg/msg/Type`` of a type reference as written in a ``.msg`` file."""
    parts = name.split("/")
    if len(parts) == 1:
        return f"{package}/msg/{name}"
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


def _dependencies(text: str, package: str) -> list[str]:
    """Type references of a .msg text (as written), sorted, primitives left out."""
    deps = set()
    for match in _FIELD_TYPE_RE.finditer(text):
        ref = match.group(1)
        if ref in _PRIMITIVES or _BOUNDED_STRING_RE.match(ref):
            continue
        deps.add(ref if "/" in ref else f"{package}/{ref}")
    return sorted(deps)


@functools.cache
def message_definition(msgtype: str) -> str:
    """The complete ``ros2msg`` definition of a type, as rosbag2 stores it in MCAP.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``.

    Returns
    -------
    str
        The type's ``.msg`` text, then every nested type once (depth first), each after
        ``=`` * 80 and ``MSG: pkg/Type`` lines. When a ``.msg`` file is not installed the
        typestore's normalized definition is used for the whole type.

    Raises
    ------
    BagError
        If the type is neither installed nor known to the typestore.
    """
    seen: set[str] = set()

    def text_of(name: str) -> str:
        path = _msg_file(name)
        if path is None:
            raise FileNotFoundError(name)
        return path.read_text(encoding="utf-8")

    def append(name: str) -> str:
        text = text_of(name)
        package = name.split("/")[0]
        out = text
        for ref in _dependencies(text, package):
            if ref in seen:
                continue
            seen.add(ref)
            out += f"\n{DELIMITER}\nMSG: {ref}\n" + append(full_name(ref, package))
        return out

    try:
        return append(msgtype)
    except FileNotFoundError:
        pass
    store = typestore()
    if msgtype not in store.fielddefs:
        raise BagError(f"unknown message type {msgtype!r}: no .msg file and not in the "
                       "ROS 2 Jazzy typestore")
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return text


def type_hash(msgtype: str) -> str:
    """The ``RIHS01_...`` type description hash of a type (as rosidl computes it)."""
    return typestore().hash_rihs01(msgtype)


def register_definition(store: Typestore, msgtype: str, definition: str) -> None:
    """Register a type (and its nested types) from a complete ``ros2msg`` definition.

    Types the store already has are left as they are.

    Raises
    ------
    BagError
        If the definition cannot be parsed.
    """
    try:
        types = get_types_from_msg(definition, msgtype)
    except Exception as exc:  # noqa: BLE001  (rosbags raises several parser errors)
        raise BagError(f"cannot parse the stored definition of {msgtype}: {exc}") from None
    store.register({k: v for k, v in types.items() if k not in store.fielddefs})
