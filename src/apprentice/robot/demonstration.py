"""A recorded demonstration of a tool path, and its CSV and ROS bag files.

A :class:`Demonstration` is what kinaesthetic teaching records and what the LAP controller learns
from: the tool (glue nozzle tip) position in the workpiece frame, in millimetres, sampled at the
times ``t``, optionally with the robot's joint angles at the same instants.

Two file formats are supported:

* **CSV**: one comment line ``# label: <label>``, one header row ``t,x,y,z[,q1..q7][,qw,qx,qy,qz]``
  (seconds, millimetres, radians, the tool's orientation as a unit quaternion), one row per
  sample. Files written elsewhere load as long as their header names the columns ``t``, ``x``,
  ``y``, ``z`` (and optionally ``q1`` ... ``q7`` and ``qw`` ... ``qz``).
* **ROS bag** (ROS 2 sqlite3 bag directory, or a ROS 1 ``.bag`` file), written and read with the
  pure-Python ``rosbags`` package, so no ROS installation is needed. Topics:

  =============================  ==================================  ===========================
  topic                          type                                content
  =============================  ==================================  ===========================
  ``/apprentice/tool_position``  ``geometry_msgs/msg/PointStamped``  tool position in **metres**
                                                                     (ROS uses SI), frame
                                                                     ``workpiece``
  ``/joint_states``              ``sensor_msgs/msg/JointState``      joint angles, rad
  ``/apprentice/label``          ``std_msgs/msg/String``             the label, once
  =============================  ==================================  ===========================

  A bag recorded on a real robot may carry ``geometry_msgs/msg/PoseStamped`` on the tool topic
  instead (its position is used) and joint states at other instants (they are interpolated onto
  the tool-position stamps). Times are taken from the message header stamps and made relative to
  the first tool-position sample. Bags carry the position only, not the tool's orientation.
"""

from __future__ import annotations

import csv
import io
import logging
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from apprentice.fileio import write_text_atomic

__all__ = ["JOINT_NAMES", "Demonstration"]

logger = logging.getLogger(__name__)

#: Names of the iiwa's joints as in the shipped URDF, in order.
JOINT_NAMES: tuple[str, ...] = tuple(f"lbr_iiwa_joint_{i}" for i in range(1, 8))

TOOL_TOPIC = "/apprentice/tool_position"
JOINT_TOPIC = "/joint_states"
LABEL_TOPIC = "/apprentice/label"
WORKPIECE_FRAME = "workpiece"
_MM_PER_M = 1000.0
#: CSV columns of the tool's orientation quaternion.
ORIENTATION_COLUMNS = ("qw", "qx", "qy", "qz")


def _as_float_array(name: str, value, ndim: int) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of numbers, got {type(value).__name__}") from exc
    if array.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        raise ValueError(f"{name} contains a NaN or infinite value at index {tuple(bad)}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Demonstration:
    """A tool path sampled in time, with the joint angles that produced it.

    Parameters
    ----------
    t : array, shape (n_samples,)
        Sample times in seconds, strictly increasing.
    position : array, shape (n_samples, 3)
        Tool (nozzle tip) position in millimetres in the workpiece frame.
    joints : array, shape (n_samples, 7), optional
        Joint angles in radians at the same instants, or ``None`` when not recorded.
    label : str
        What was demonstrated, e.g. ``"figurine_a"`` or ``"figurine_b/head"``.
    orientation : array, shape (n_samples, 4), optional
        The tool (nozzle) frame's orientation in the workpiece frame at the same instants, unit
        quaternions ``(w, x, y, z)`` (the nozzle axis is the frame's third axis), or ``None``.

    Raises
    ------
    ValueError
        If the shapes disagree, a value is NaN or infinite, or ``t`` is not strictly increasing.
    """

    t: np.ndarray
    position: np.ndarray
    joints: np.ndarray | None = None
    label: str = ""
    orientation: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = _as_float_array("t", self.t, 1)
        position = _as_float_array("position", self.position, 2)
        if len(t) < 2:
            raise ValueError(f"t must hold at least 2 samples, got {len(t)}")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise ValueError(
                f"t must be strictly increasing; t[{i + 1}]={t[i + 1]} <= t[{i}]={t[i]}"
            )
        if position.shape != (len(t), 3):
            raise ValueError(f"position must have shape ({len(t)}, 3), got {position.shape}")
        joints = None
        if self.joints is not None:
            joints = _as_float_array("joints", self.joints, 2)
            if joints.shape != (len(t), len(JOINT_NAMES)):
                raise ValueError(
                    f"joints must have shape ({len(t)}, {len(JOINT_NAMES)}), got {joints.shape}"
                )
        orientation = None
        if self.orientation is not None:
            orientation = _as_float_array("orientation", self.orientation, 2)
            if orientation.shape != (len(t), 4):
                raise ValueError(
                    f"orientation must have shape ({len(t)}, 4), got {orientation.shape}"
                )
            norm = np.linalg.norm(orientation, axis=1)
            if np.any(np.abs(norm - 1.0) > 1e-3):
                i = int(np.argmax(np.abs(norm - 1.0) > 1e-3))
                raise ValueError(
                    f"orientation must hold unit quaternions (w, x, y, z): "
                    f"orientation[{i}] has norm {norm[i]:.6g}"
                )
        if not isinstance(self.label, str):
            raise TypeError(f"label must be a str, got {type(self.label).__name__}")
        if "\n" in self.label:
            raise ValueError("label must be a single line")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "orientation", orientation)

    # ------------------------------------------------------------------ properties
    @property
    def n_samples(self) -> int:
        """Number of samples P."""
        return len(self.t)

    @property
    def duration(self) -> float:
        """Time from the first to the last sample, in seconds."""
        return float(self.t[-1] - self.t[0])

    @property
    def sample_rate(self) -> float:
        """Mean sampling rate in Hz."""
        return (self.n_samples - 1) / self.duration

    @property
    def path_length(self) -> float:
        """Length of the tool path in millimetres."""
        return float(np.linalg.norm(np.diff(self.position, axis=0), axis=1).sum())

    def __repr__(self) -> str:
        joints = "with joints" if self.joints is not None else "no joints"
        return (
            f"Demonstration(label={self.label!r}, n_samples={self.n_samples}, "
            f"duration={self.duration:.3f} s, {self.sample_rate:.1f} Hz, {joints})"
        )

    # ------------------------------------------------------------------ CSV
    def save_csv(self, path: str | os.PathLike) -> Path:
        """Write the demonstration to a CSV file (atomically: temp file, then rename).

        Parameters
        ----------
        path : path-like
            Destination file.

        Returns
        -------
        Path
            The written file.
        """
        header = ["t", "x", "y", "z"]
        columns = [self.t[:, None], self.position]
        if self.joints is not None:
            header += [f"q{i}" for i in range(1, len(JOINT_NAMES) + 1)]
            columns.append(self.joints)
        if self.orientation is not None:
            header += list(ORIENTATION_COLUMNS)
            columns.append(self.orientation)
        buffer = io.StringIO()
        buffer.write(f"# label: {self.label}\n")
        buffer.write(",".join(header) + "\n")
        np.savetxt(buffer, np.hstack(columns), delimiter=",", fmt="%.10g")
        path = Path(path)
        write_text_atomic(path, buffer.getvalue(), newline="")
        logger.info("wrote %r to %s", self, path)
        return path

    @classmethod
    def load_csv(cls, path: str | os.PathLike, label: str | None = None) -> Demonstration:
        """Read a demonstration from a CSV file written by :meth:`save_csv` or elsewhere.

        Parameters
        ----------
        path : path-like
            The CSV file; ``#`` lines are comments, ``# label: ...`` sets the label.
        label : str, optional
            Overrides the label found in the file.

        Raises
        ------
        ValueError
            If a required column is missing or a value cannot be read as a number (the message
            names the line).
        """
        path = Path(path)
        found_label = ""
        rows: list[list[float]] = []
        header: list[str] | None = None
        with path.open(newline="") as handle:
            for lineno, row in enumerate(csv.reader(handle), start=1):
                if not row or not "".join(row).strip():
                    continue
                if row[0].lstrip().startswith("#"):
                    text = ",".join(row).lstrip()[1:].strip()
                    if text.startswith("label:"):
                        found_label = text[len("label:") :].strip()
                    continue
                if header is None:
                    header = [name.strip().lower() for name in row]
                    missing = [c for c in ("t", "x", "y", "z") if c not in header]
                    if missing:
                        raise ValueError(f"{path}:{lineno}: header lacks column(s) {missing}")
                    continue
                if len(row) != len(header):
                    raise ValueError(
                        f"{path}:{lineno}: expected {len(header)} values, got {len(row)}"
                    )
                try:
                    rows.append([float(v) for v in row])
                except ValueError as exc:
                    raise ValueError(f"{path}:{lineno}: {exc}") from exc
        if header is None or not rows:
            raise ValueError(f"{path}: no header row or no samples")
        data = np.array(rows)
        col = {name: i for i, name in enumerate(header)}
        joint_cols = [f"q{i}" for i in range(1, len(JOINT_NAMES) + 1)]
        joints = (
            data[:, [col[c] for c in joint_cols]] if all(c in col for c in joint_cols) else None
        )
        orientation = (
            data[:, [col[c] for c in ORIENTATION_COLUMNS]]
            if all(c in col for c in ORIENTATION_COLUMNS)
            else None
        )
        try:
            return cls(
                t=data[:, col["t"]],
                position=data[:, [col["x"], col["y"], col["z"]]],
                joints=joints,
                label=found_label if label is None else label,
                orientation=orientation,
            )
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    # ------------------------------------------------------------------ ROS bags
    def save_rosbag(self, path: str | os.PathLike, start_ns: int = 0) -> Path:
        """Write the demonstration as a ROS bag (atomically).

        A path ending in ``.bag`` becomes a ROS 1 bag file; any other path a ROS 2 bag directory.

        Parameters
        ----------
        path : path-like
            Destination ``.bag`` file or ROS 2 bag directory.
        start_ns : int
            Stamp (ns) of ``t = 0``; ``t`` must then not go below ``-start_ns``.
        """
        path = Path(path)
        stamps = start_ns + np.round(self.t * 1e9).astype(np.int64)
        if stamps[0] < 0:
            raise ValueError(f"t[0]={self.t[0]} s gives a negative stamp; pass a larger start_ns")
        ros1 = path.suffix == ".bag"
        tmp_parent = Path(tempfile.mkdtemp(prefix=".tmp-", dir=path.parent))
        tmp = tmp_parent / path.name
        try:
            if ros1:
                self._write_ros1(tmp, stamps)
            else:
                self._write_ros2(tmp, stamps)
            _replace_path(tmp, path)
        finally:
            shutil.rmtree(tmp_parent, ignore_errors=True)
        logger.info("wrote %r to ROS %d bag %s", self, 1 if ros1 else 2, path)
        return path

    def _messages(self, typestore, stamps: np.ndarray):
        """Yield (topic, msgtype, stamp_ns, message) in time order."""
        types = typestore.types
        header_kwargs = (
            {"seq": 0} if "seq" in types["std_msgs/msg/Header"].__dataclass_fields__ else {}
        )

        def header(ns: int, frame: str):
            stamp = types["builtin_interfaces/msg/Time"](
                sec=int(ns // 10**9), nanosec=int(ns % 10**9)
            )
            return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame, **header_kwargs)

        yield (
            LABEL_TOPIC,
            "std_msgs/msg/String",
            int(stamps[0]),
            types["std_msgs/msg/String"](data=self.label),
        )
        empty = np.zeros(0)
        for k, ns in enumerate(stamps):
            ns = int(ns)
            x, y, z = self.position[k] / _MM_PER_M
            point = types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))
            yield (
                TOOL_TOPIC,
                "geometry_msgs/msg/PointStamped",
                ns,
                types["geometry_msgs/msg/PointStamped"](
                    header=header(ns, WORKPIECE_FRAME), point=point
                ),
            )
            if self.joints is not None:
                yield (
                    JOINT_TOPIC,
                    "sensor_msgs/msg/JointState",
                    ns,
                    types["sensor_msgs/msg/JointState"](
                        header=header(ns, ""),
                        name=list(JOINT_NAMES),
                        position=np.asarray(self.joints[k], dtype=np.float64),
                        velocity=empty,
                        effort=empty,
                    ),
                )

    def _write_ros2(self, path: Path, stamps: np.ndarray) -> None:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore

        typestore = get_typestore(Stores.ROS2_HUMBLE)
        with Writer(path, version=8) as writer:
            connections = {}
            for topic, msgtype, ns, msg in self._messages(typestore, stamps):
                if topic not in connections:
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
                writer.write(connections[topic], ns, typestore.serialize_cdr(msg, msgtype))

    def _write_ros1(self, path: Path, stamps: np.ndarray) -> None:
        from rosbags.rosbag1 import Writer
        from rosbags.typesys import Stores, get_typestore

        typestore = get_typestore(Stores.ROS1_NOETIC)
        with Writer(path) as writer:
            connections = {}
            for topic, msgtype, ns, msg in self._messages(typestore, stamps):
                if topic not in connections:
                    connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
                writer.write(connections[topic], ns, typestore.serialize_ros1(msg, msgtype))

    @classmethod
    def load_rosbag(
        cls,
        path: str | os.PathLike,
        tool_topic: str = TOOL_TOPIC,
        joint_topic: str = JOINT_TOPIC,
        label: str | None = None,
    ) -> Demonstration:
        """Read a demonstration from a ROS 1 ``.bag`` file or a ROS 2 bag directory.

        Parameters
        ----------
        path : path-like
            The bag.
        tool_topic : str
            Topic of ``geometry_msgs/msg/PointStamped`` or ``PoseStamped`` tool positions (m).
        joint_topic : str
            Topic of ``sensor_msgs/msg/JointState``; used when present, interpolated onto the
            tool stamps and reordered by :data:`JOINT_NAMES`.
        label : str, optional
            Overrides the label found on ``/apprentice/label``.

        Raises
        ------
        ValueError
            If the bag has nothing on ``tool_topic`` or a joint is missing from the joint states.
        """
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        path = Path(path)
        tool_t, tool_p, joint_t, joint_q = [], [], [], []
        found_label = ""
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            wanted = [
                c for c in reader.connections if c.topic in (tool_topic, joint_topic, LABEL_TOPIC)
            ]
            for connection, _, raw in reader.messages(connections=wanted):
                # a message class made from the bag's own definitions: its fields are dynamic
                msg: Any = reader.deserialize(raw, connection.msgtype)
                if connection.topic == LABEL_TOPIC:
                    found_label = msg.data
                    continue
                ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                if connection.topic == tool_topic:
                    point = msg.pose.position if hasattr(msg, "pose") else msg.point
                    tool_t.append(ns)
                    tool_p.append((point.x, point.y, point.z))
                else:
                    index = {name: i for i, name in enumerate(msg.name)}
                    missing = [n for n in JOINT_NAMES if n not in index]
                    if missing:
                        raise ValueError(f"{path}: {joint_topic} lacks joint(s) {missing}")
                    joint_t.append(ns)
                    joint_q.append([msg.position[index[n]] for n in JOINT_NAMES])
        if not tool_t:
            raise ValueError(f"{path}: no messages on {tool_topic}")
        order = np.argsort(tool_t, kind="stable")
        t0 = tool_t[order[0]]
        t = (np.asarray(tool_t)[order] - t0) / 1e9
        position = np.asarray(tool_p)[order] * _MM_PER_M
        joints = None
        if joint_t:
            jt = (np.asarray(joint_t) - t0) / 1e9
            jorder = np.argsort(jt, kind="stable")
            jt, jq = jt[jorder], np.asarray(joint_q)[jorder]
            joints = np.column_stack([np.interp(t, jt, jq[:, j]) for j in range(jq.shape[1])])
        return cls(
            t=t, position=position, joints=joints, label=found_label if label is None else label
        )


def _replace_path(src: Path, dst: Path) -> None:
    """Move a freshly written file or directory over ``dst``, keeping ``dst`` until it is ready."""
    if dst.is_dir() and not dst.is_symlink():
        old = dst.with_name(f".{dst.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(dst, old)
        os.replace(src, dst)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(src, dst)
