"""Write MCAP bags laid out the way ``ros2 bag record`` (ROS 2 Jazzy, storage ``mcap``) writes them.

A file written here opens on its own (no ``metadata.yaml`` beside it) in ``ros2 bag info`` /
``ros2 bag play``, in rosbags (``rosbags.highlevel.AnyReader``) and in ``mcap_ros2``'s decoder.

Layout, as rosbag2 Jazzy writes it (rosbag2_storage_mcap ``mcap_storage.cpp``, rosbag2_cpp
``local_message_definition_source.cpp`` / ``sequential_writer.cpp``, rosbag2_storage ``yaml.hpp``
and ``qos.cpp``):

* MCAP header profile ``ros2``; chunked, uncompressed; Statistics record and summary offsets.
* One Schema per message type: name ``pkg/msg/Type``, encoding ``ros2msg``, data = the root
  ``.msg`` text verbatim, then each dependency once (depth first, dependencies of one file in
  sorted order) as ``"\\n" + "=" * 80 + "\\nMSG: pkg/Type\\n" + <its .msg text>``.
* One Channel per topic: message encoding ``cdr``, metadata ``offered_qos_profiles`` (YAML text
  of a sequence of QoS mappings, policies as strings) and ``topic_type_hash`` (``RIHS01_<hex>``).
* Messages: the serialized CDR bytes as received; log time = receive time, publish time = send
  time.
* A Metadata record ``rosbag2`` with key ``serialized_metadata`` (YAML of rosbag2 ``BagMetadata``,
  version 9). rosbag2 writes it twice: once right after opening the file and once before closing
  it; its reader takes the last one. This module does the same.

rclpy is not imported here; ``.msg`` files are found through ``ament_index_python``.
"""
from __future__ import annotations

import functools
import os
import re
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

__all__ = ["BagWriter", "message_definition", "qos_profiles_yaml", "type_hash_string"]

# rosbag2 BagMetadata version written by Jazzy (QoS policies serialized as strings).
METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_IDENTIFIER = "mcap"
SERIALIZATION_FORMAT = "cdr"
SCHEMA_ENCODING = "ros2msg"
PROFILE = "ros2"
DEFINITION_SEPARATOR = "=" * 80

# rmw_time_t RMW_DURATION_INFINITE = {9223372036, 854775807}, i.e. INT64_MAX nanoseconds.
_INT64_MAX = 2**63 - 1
_NS_PER_S = 1_000_000_000
# mcap's C++ writer default chunk size (rosbag2 does not change it unless configured).
_CHUNK_SIZE = 768 * 1024
# A chunk is handed to the operating system once its first message is this old (or it is full),
# so a writer that is killed loses at most about this much of its recording.
MAX_UNWRITTEN_S = 1.0
_MAX_DEFINITION_DEPTH = 50

# ---------------------------------------------------------------------------------------------
# Message definitions


# Built-in field types of the .msg format; they have no definition file of their own.
# (rosbag2's list lacks wstring; a wstring field would otherwise be looked up as a message.)
_PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring",
})
_ROS_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_NAME_RE = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")
# First token of a field or constant line: a type name, optionally with an array suffix
# ([], [N], [<=N]). Bounded strings ("string<=N") never match, as in rosbag2's parser, and they
# are primitives anyway.
_FIELD_TYPE_RE = re.compile(r"^([A-Za-z0-9_/]+)(?:\[[^\]]*\])?$")


def _split_type_name(type_name: str) -> tuple[str, str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> (pkg, 'msg', Type)."""
    m = _TYPE_NAME_RE.match(type_name.strip()) if isinstance(type_name, str) else None
    if not m:
        raise ValueError(f"not a ROS message type name (pkg/msg/Type or pkg/Type): {type_name!r}")
    return m.group(1), m.group(2) or "msg", m.group(3)


def full_type_name(type_name: str) -> str:
    """The topic type as rosbag2 records it: 'pkg/msg/Type' (also from 'pkg/Type')."""
    pkg, ns, name = _split_type_name(type_name)
    return f"{pkg}/{ns}/{name}"


@functools.lru_cache(maxsize=None)
def _msg_file_text(pkg: str, ns: str, name: str) -> str:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    try:
        share = get_package_share_directory(pkg)
    except PackageNotFoundError as exc:
        raise LookupError(f"no .msg definition for {pkg}/{ns}/{name}: {exc}") from None
    path = Path(share) / ns / f"{name}.msg"
    try:
        # bytes, not text mode: the file goes into the bag verbatim (no newline translation)
        return path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise LookupError(f"no .msg definition for {pkg}/{ns}/{name}: {path} does not exist") from None


def _msg_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text as 'pkg/Type', sorted (rosbag2 keeps a std::set)."""
    deps = set()
    for line in text.split("\n"):
        tokens = line.split(None, 1)
        if not tokens or tokens[0].startswith("#"):
            continue
        m = _FIELD_TYPE_RE.match(tokens[0])
        if not m or len(tokens) < 2:
            continue
        typ = m.group(1)
        if typ in _PRIMITIVE_TYPES:
            continue
        deps.add(typ if "/" in typ else f"{package}/{typ}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def _full_definition(pkg: str, ns: str, name: str) -> str:
    seen: set[str] = set()

    def append(pkg: str, ns: str, name: str, depth: int) -> str:
        if depth <= 0:
            raise ValueError(f"message definition of {pkg}/{ns}/{name} nests too deeply")
        text = _msg_file_text(pkg, ns, name)
        parts = [text]
        for dep in _msg_dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f"\n{DEFINITION_SEPARATOR}\nMSG: {dep}\n")
            parts.append(append(*_split_type_name(dep), depth - 1))
        return "".join(parts)

    return append(pkg, ns, name, _MAX_DEFINITION_DEPTH)


def message_definition(type_name: str) -> str:
    """rosbag2's ``ros2msg`` schema text of a message type ('pkg/msg/Type' or 'pkg/Type').

    The root .msg file verbatim, then every dependency once, recursively, each introduced by a
    line of 80 '=' and a line 'MSG: pkg/Type'. Raises LookupError if a .msg file is not found.
    """
    return _full_definition(*_split_type_name(type_name))


# ---------------------------------------------------------------------------------------------
# QoS profiles

# rmw enum values (rmw/types.h, Jazzy) -> rmw_qos_*_policy_to_str names; 'unknown' as rosbag2.
_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_RELIABILITY = {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"}
_DURABILITY = {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"}
_LIVELINESS = {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"}


def _policy(value: Any, names: Mapping[int, str], kind: str) -> str:
    if isinstance(value, str):
        name = value.strip().lower()
        if name in names.values():
            return name
    elif value is not None:
        try:
            number = int(value)  # rclpy's policy enums are IntEnums
        except (TypeError, ValueError):
            number = None
        if number in names:
            return names[number]
    raise ValueError(f"QoS {kind}: unsupported value {value!r}")


def _duration(value: Any, kind: str) -> dict[str, int]:
    """-> {'sec': , 'nsec': } as rmw_time_t; rclpy Duration, {sec, nsec}, (sec, nsec) or int ns."""
    if value is None:
        return {"sec": 0, "nsec": 0}
    if isinstance(value, Mapping):
        return {"sec": int(value["sec"]), "nsec": int(value["nsec"])}
    if isinstance(value, (tuple, list)) and len(value) == 2:
        return {"sec": int(value[0]), "nsec": int(value[1])}
    if hasattr(value, "nanoseconds"):  # rclpy.duration.Duration (Infinite = INT64_MAX ns)
        value = value.nanoseconds
    elif hasattr(value, "sec") and hasattr(value, "nsec"):
        return {"sec": int(value.sec), "nsec": int(value.nsec)}
    if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
        sec, nsec = divmod(value, _NS_PER_S)
        return {"sec": sec, "nsec": nsec}
    raise ValueError(f"QoS {kind}: unsupported duration {value!r}")


def _field(profile: Any, key: str) -> Any:
    if isinstance(profile, Mapping):
        return profile.get(key)
    return getattr(profile, key, None)


def _qos_dict(profile: Any) -> dict[str, Any]:
    if hasattr(profile, "qos_profile") and not isinstance(profile, Mapping):
        profile = profile.qos_profile  # a TopicEndpointInfo
    depth = _field(profile, "depth")
    return {
        "history": _policy(_field(profile, "history"), _HISTORY, "history"),
        "depth": int(depth or 0),
        "reliability": _policy(_field(profile, "reliability"), _RELIABILITY, "reliability"),
        "durability": _policy(_field(profile, "durability"), _DURABILITY, "durability"),
        "deadline": _duration(_field(profile, "deadline"), "deadline"),
        "lifespan": _duration(_field(profile, "lifespan"), "lifespan"),
        "liveliness": _policy(_field(profile, "liveliness"), _LIVELINESS, "liveliness"),
        "liveliness_lease_duration": _duration(_field(profile, "liveliness_lease_duration"),
                                               "liveliness_lease_duration"),
        "avoid_ros_namespace_conventions": bool(_field(profile, "avoid_ros_namespace_conventions")),
    }


def _qos_dicts(profiles: Any) -> list[dict[str, Any]]:
    if profiles is None:
        return []
    if isinstance(profiles, Mapping) or hasattr(profiles, "reliability") or hasattr(profiles, "qos_profile"):
        profiles = [profiles]  # a single profile
    return [_qos_dict(p) for p in profiles]


class _YamlDumper(yaml.SafeDumper):
    """Block style like yaml-cpp's Dump; multi-line strings (a run configuration) as literal blocks."""


def _represent_str(dumper: yaml.SafeDumper, data: str) -> yaml.Node:
    return dumper.represent_scalar("tag:yaml.org,2002:str", data, style="|" if "\n" in data else None)


_YamlDumper.add_representer(str, _represent_str)


def _dump_yaml(data: Any) -> str:
    return yaml.dump(data, Dumper=_YamlDumper, sort_keys=False, default_flow_style=False, allow_unicode=True)


def qos_profiles_yaml(profiles: Any) -> str:
    """The channel metadata 'offered_qos_profiles' as rosbag2 Jazzy writes it.

    A YAML sequence of mappings (keys in rosbag2's order), policies as strings, durations as
    {sec, nsec} (infinite = {sec: 9223372036, nsec: 854775807}); an empty list gives '[]'.
    ``profiles``: rclpy QoSProfile objects (e.g. TopicEndpointInfo.qos_profile), TopicEndpointInfo
    objects or plain dicts with the same keys (policies as strings or rmw enum numbers), or one
    of these on its own.
    """
    return _qos_yaml(_qos_dicts(profiles))


def _qos_yaml(dicts: list[dict[str, Any]]) -> str:
    return _dump_yaml(dicts).rstrip("\n")


def type_hash_string(type_hash: Any) -> str:
    """A topic type hash as rosbag2 records it: 'RIHS01_<64 hex>' ('' if unset or invalid).

    Accepts the string itself, rclpy's TypeHash (TopicEndpointInfo.topic_type_hash) or a dict
    {'version': , 'value': bytes}.
    """
    if type_hash is None:
        return ""
    if isinstance(type_hash, str):
        return type_hash
    if isinstance(type_hash, Mapping):
        version, value = type_hash.get("version", -1), type_hash.get("value", b"")
    else:
        version, value = getattr(type_hash, "version", -1), getattr(type_hash, "value", b"")
    if not isinstance(version, int) or version <= 0 or not isinstance(value, (bytes, bytearray)) \
            or len(value) != 32:
        return ""
    return f"RIHS{version:02d}_{bytes(value).hex()}"


# ---------------------------------------------------------------------------------------------
# Writer


@dataclass
class _Topic:
    name: str
    type: str
    channel_id: int
    qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0
    sequence: int = 0


class BagWriter:
    """One MCAP file as ``ros2 bag record -s mcap`` (Jazzy) lays it out.

    Usage::

        with BagWriter("runs/x/x_0.mcap", custom_data={"run_config": text}) as bag:
            bag.add_topic("/amb/angle", "amb_interfaces/msg/Angle", qos_profiles=[info.qos_profile],
                          type_hash=str(info.topic_type_hash))
            bag.write("/amb/angle", raw_cdr_bytes, log_time_ns=receive_ns, publish_time_ns=send_ns)
            bag.attach("config.yaml", text.encode())

    Thread-safe (one lock). Every chunk reaches the operating system within MAX_UNWRITTEN_S of
    its first message (with `flush_due` called from a timer while messages pause), so a killed
    writer leaves a file readable up to there (amb_bringup.bag_recovery). ``close`` writes the
    final 'rosbag2' metadata record and the summary;
    it can be called more than once.
    """

    def __init__(self, path: str | os.PathLike, *, custom_data: Mapping[str, str] | None = None):
        from mcap import __version__ as mcap_version
        from mcap.writer import CompressionType, Writer

        self._path = Path(path)
        if self._path.suffix != ".mcap":
            raise ValueError(f"{self._path}: an MCAP bag file name ends in .mcap (readers go by it)")
        self._custom_data: dict[str, str] = {}
        for key, value in (custom_data or {}).items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise TypeError(f"custom_data holds strings only: {key!r}: {value!r}")
            self._custom_data[key] = value
        self._lock = threading.Lock()
        self._topics: dict[str, _Topic] = {}
        self._schema_ids: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._closed = False
        self._unwritten_since: float | None = None    # time.monotonic() of the oldest message not written out
        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = open(self._path, "wb")
        try:
            self._writer = Writer(self._stream, chunk_size=_CHUNK_SIZE, compression=CompressionType.NONE)
            self._writer.start(profile=PROFILE, library=f"amb_bringup.bag (mcap-python {mcap_version})")
            # rosbag2 stores its metadata once right after opening the file, and again at close.
            self._write_rosbag2_metadata()
        except BaseException:
            self._closed = True
            self._stream.close()
            raise

    # -- context manager --
    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic (every added topic, in the order added)."""
        with self._lock:
            return {name: t.count for name, t in self._topics.items()}

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"{self._path}: bag is closed")

    def add_topic(self, topic: str, type_name: str, *, qos_profiles: Iterable[Any] = (),
                  type_hash: Any = "", definition: str | None = None) -> None:
        """Register a topic: its Schema (once per type) and its Channel.

        ``qos_profiles``: the offered QoS of the topic's publishers (rclpy QoSProfile objects,
        TopicEndpointInfo objects or dicts); ``type_hash``: 'RIHS01_...' or rclpy's TypeHash;
        ``definition``: the schema text as another bag recorded it (default: built from the
        installed .msg files). Adding a topic again with the same type does nothing; with
        another type it is an error.
        """
        full_type = full_type_name(type_name)
        qos = _qos_dicts(qos_profiles)
        hash_text = type_hash_string(type_hash)
        with self._lock:
            self._check_open()
            existing = self._topics.get(topic)
            if existing is not None:
                if existing.type != full_type:
                    raise ValueError(f"topic {topic!r} already added with type {existing.type}, not {full_type}")
                return
            schema_id = self._schema_ids.get(full_type)
            if schema_id is None:
                definition = message_definition(full_type) if definition is None else definition
                schema_id = self._writer.register_schema(
                    name=full_type, encoding=SCHEMA_ENCODING, data=definition.encode("utf-8"))
                self._schema_ids[full_type] = schema_id
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding=SERIALIZATION_FORMAT, schema_id=schema_id,
                metadata={"offered_qos_profiles": _qos_yaml(qos),
                          "topic_type_hash": hash_text})
            self._topics[topic] = _Topic(topic, full_type, channel_id, qos, hash_text)

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message exactly as received.

        ``log_time_ns``: receive time; ``publish_time_ns``: send time (defaults to the receive
        time). Sequence numbers count per channel from 1.
        """
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        if log_time_ns < 0 or publish_time_ns < 0:
            raise ValueError(f"{topic}: timestamps must not be negative ({log_time_ns}, {publish_time_ns})")
        payload = bytes(data)
        with self._lock:
            self._check_open()
            t = self._topics.get(topic)
            if t is None:
                raise KeyError(f"unknown topic {topic!r}: add_topic() it before writing")
            t.sequence += 1
            self._writer.add_message(channel_id=t.channel_id, log_time=log_time_ns, data=payload,
                                     publish_time=publish_time_ns, sequence=t.sequence & 0xFFFFFFFF)
            t.count += 1
            self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns, log_time_ns)
            self._end_ns = log_time_ns if self._end_ns is None else max(self._end_ns, log_time_ns)
            if self._unwritten_since is None:
                self._unwritten_since = time.monotonic()
            self._flush_due()

    def flush_due(self) -> None:
        """Hand the chunk in progress to the operating system if its first message is
        MAX_UNWRITTEN_S old; for a caller's timer, so that a pause in the messages does not keep
        the last ones in memory."""
        with self._lock:
            if not self._closed:
                self._flush_due()

    def _flush_due(self) -> None:
        if self._unwritten_since is not None and time.monotonic() - self._unwritten_since >= MAX_UNWRITTEN_S:
            self._writer.flush()        # closes the chunk, writes it and its index, flushes the file
            self._unwritten_since = None

    def attach(self, name: str, data: bytes, media_type: str = "application/yaml") -> None:
        """Add an MCAP Attachment record (e.g. the run configuration file)."""
        payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
        with self._lock:
            self._check_open()
            now = time.time_ns()
            self._writer.add_attachment(create_time=now, log_time=now, name=name,
                                        media_type=media_type, data=payload)

    def _bag_metadata(self) -> dict[str, Any]:
        """The rosbag2 BagMetadata (version 9) of what has been written so far, as a dict."""
        total = sum(t.count for t in self._topics.values())
        if self._start_ns is None:
            # rosbag2 starts from time_point(nanoseconds::max()) and keeps it for an empty bag
            start, duration = _INT64_MAX, 0
        else:
            start, duration = self._start_ns, self._end_ns - self._start_ns
        file_name = self._path.name
        return {
            "version": METADATA_VERSION,
            "storage_identifier": STORAGE_IDENTIFIER,
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": SERIALIZATION_FORMAT,
                        # version >= 9: a YAML sequence here (the channel metadata holds it as text)
                        "offered_qos_profiles": [dict(q) for q in t.qos],
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [file_name],
            "files": [{
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": total,
            }],
            "custom_data": dict(self._custom_data) or None,
            "ros_distro": ROS_DISTRO,
        }

    def _write_rosbag2_metadata(self) -> None:
        self._writer.add_metadata("rosbag2", {"serialized_metadata": _dump_yaml(self._bag_metadata())})

    def close(self) -> None:
        """Write the final 'rosbag2' metadata record, the summary (with Statistics) and the footer."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            try:
                try:
                    self._write_rosbag2_metadata()
                finally:
                    self._writer.finish()
            finally:
                self._stream.close()
