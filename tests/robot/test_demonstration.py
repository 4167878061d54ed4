"""Demonstrations: validation, and round trips through CSV and ROS bags."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from apprentice.robot.demonstration import JOINT_NAMES, Demonstration


def _demo(n: int = 25, joints: bool = True, label: str = "figurine_a") -> Demonstration:
    rng = np.random.default_rng(n)
    t = np.arange(n) * 0.02
    position = np.column_stack([100 * np.cos(t), 80 * np.sin(t), np.zeros(n)]) + rng.normal(
        0, 0.1, (n, 3)
    )
    q = rng.uniform(-2, 2, (n, 7)) if joints else None
    return Demonstration(t=t, position=position, joints=q, label=label)


def _assert_same(a: Demonstration, b: Demonstration, atol: float = 1e-9) -> None:
    np.testing.assert_allclose(a.t - a.t[0], b.t - b.t[0], atol=atol)
    np.testing.assert_allclose(a.position, b.position, atol=atol)
    if a.joints is None:
        assert b.joints is None
    else:
        np.testing.assert_allclose(a.joints, b.joints, atol=atol)
    assert a.label == b.label


def test_properties():
    d = _demo(51)
    assert d.n_samples == 51
    assert d.duration == pytest.approx(1.0)
    assert d.sample_rate == pytest.approx(50.0)
    assert d.path_length > 0
    assert "50.0 Hz" in repr(d)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"t": [0.0, 0.0, 1.0]}, "strictly increasing"),
        ({"position": np.zeros((3, 2))}, r"position must have shape \(3, 3\)"),
        ({"position": [[0, 0, 0], [np.nan, 0, 0], [0, 0, 0]]}, "NaN"),
        ({"joints": np.zeros((3, 6))}, "joints must have shape"),
        ({"t": [0.0]}, "at least 2"),
        ({"label": 3}, "label must be a str"),
    ],
)
def test_validation_names_the_argument(kwargs, message):
    base = {"t": [0.0, 0.5, 1.0], "position": np.zeros((3, 3)), "joints": None, "label": "x"}
    base.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=message):
        Demonstration(**base)


def test_arrays_are_read_only_copies():
    position = np.zeros((3, 3))
    d = Demonstration(t=[0, 1, 2], position=position)
    position[0, 0] = 5
    assert d.position[0, 0] == 0
    with pytest.raises(ValueError):
        d.position[0, 0] = 1


@pytest.mark.parametrize("joints", [True, False])
def test_csv_round_trip(tmp_path, joints):
    d = _demo(joints=joints)
    path = d.save_csv(tmp_path / "demo.csv")
    text = path.read_text().splitlines()
    assert text[0] == "# label: figurine_a"
    assert text[1].startswith("t,x,y,z")
    _assert_same(d, Demonstration.load_csv(path), atol=1e-6)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_csv_errors_name_the_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,x,y,z\n0,1,2,3\n0.02,1,two,3\n")
    with pytest.raises(ValueError, match=r"bad.csv:3"):
        Demonstration.load_csv(path)
    path.write_text("time,x,y\n0,1,2\n")
    with pytest.raises(ValueError, match="lacks column"):
        Demonstration.load_csv(path)


@settings(max_examples=15, deadline=None)
@given(
    label=st.text(st.characters(codec="utf-8", exclude_characters="\n\r"), max_size=20),
    n=st.integers(2, 40),
)
def test_csv_round_trip_property(tmp_path_factory, label, n):
    d = _demo(n, label=label.strip())
    path = d.save_csv(tmp_path_factory.mktemp("csv") / "d.csv")
    _assert_same(d, Demonstration.load_csv(path), atol=1e-6)


@pytest.mark.parametrize("name", ["demo_ros2", "demo.bag"])
def test_rosbag_round_trip(tmp_path, name):
    d = _demo()
    path = d.save_rosbag(tmp_path / name, start_ns=1_700_000_000 * 10**9)
    back = Demonstration.load_rosbag(path)
    _assert_same(d, back, atol=1e-6)
    # Overwriting keeps a valid bag in place.
    d2 = _demo(10, joints=False, label="head")
    d2.save_rosbag(path)
    _assert_same(d2, Demonstration.load_rosbag(path), atol=1e-6)


def test_rosbag_with_pose_stamped_and_unaligned_joints(tmp_path):
    """A bag as a real robot would record it: PoseStamped, joints at other stamps and order."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    path = tmp_path / "real"
    names = list(reversed(JOINT_NAMES))
    with Writer(path, version=8) as w:
        pose_c = w.add_connection("/tool", "geometry_msgs/msg/PoseStamped", typestore=ts)
        js_c = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        for k in range(5):
            ns = 10**9 + k * 20_000_000
            hdr = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                frame_id="workpiece",
            )
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=0.001 * k, y=0.0, z=0.0),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            )
            msg = T["geometry_msgs/msg/PoseStamped"](header=hdr, pose=pose)
            w.write(pose_c, ns, ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))
            ns_j = ns + 10_000_000  # half a sample later
            hdr_j = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=ns_j // 10**9, nanosec=ns_j % 10**9),
                frame_id="",
            )
            js = T["sensor_msgs/msg/JointState"](
                header=hdr_j,
                name=names,
                position=np.arange(7, dtype=float)[::-1] * 0.0 + k,  # every joint = k
                velocity=np.zeros(0),
                effort=np.zeros(0),
            )
            w.write(js_c, ns_j, ts.serialize_cdr(js, "sensor_msgs/msg/JointState"))
    d = Demonstration.load_rosbag(path, tool_topic="/tool", label="real")
    np.testing.assert_allclose(d.t, np.arange(5) * 0.02, atol=1e-9)
    np.testing.assert_allclose(d.position[:, 0], np.arange(5.0))
    # joints at k + 10 ms: interpolated back onto the tool stamps -> k - 0.5, clipped at the start
    np.testing.assert_allclose(d.joints[:, 0], [0, 0.5, 1.5, 2.5, 3.5])
    assert d.label == "real"


def test_rosbag_without_tool_topic(tmp_path):
    path = _demo().save_rosbag(tmp_path / "b")
    with pytest.raises(ValueError, match="no messages on /nope"):
        Demonstration.load_rosbag(path, tool_topic="/nope")


def test_the_tools_orientation_round_trips_through_csv_and_bad_ones_are_named(tmp_path):
    d = _demo(10)
    rng = np.random.default_rng(3)
    q = rng.normal(size=(10, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    with_orientation = Demonstration(t=d.t, position=d.position, joints=d.joints, orientation=q)
    path = with_orientation.save_csv(tmp_path / "pose.csv")
    assert path.read_text().splitlines()[1].endswith(",qw,qx,qy,qz")
    back = Demonstration.load_csv(path)
    np.testing.assert_allclose(back.orientation, q, atol=1e-9)
    assert Demonstration.load_csv(d.save_csv(tmp_path / "plain.csv")).orientation is None
    with pytest.raises(ValueError, match=r"orientation\[2\] has norm 2"):
        Demonstration(
            t=d.t, position=d.position, orientation=np.where(np.arange(10)[:, None] == 2, 2 * q, q)
        )
    with pytest.raises(ValueError, match=r"orientation must have shape \(10, 4\)"):
        Demonstration(t=d.t, position=d.position, orientation=q[:, :3])
    text = path.read_text().splitlines()
    text[3] = ",".join([*text[3].split(",")[:-4], "2", "0", "0", "0"])
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError, match=r"pose.csv: orientation must hold unit quaternions"):
        Demonstration.load_csv(path)
