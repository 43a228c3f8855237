"""The Foxglove channels decode, with the schema stored in the file, to the logged poses.

google.protobuf is not a dependency, so a minimal protobuf wire-format decoder (below) reads the
messages, and the schema's FileDescriptorSet is decoded with it to check the field numbers and
types that the fast encoder hard-codes.  The bytes are also compared with the foxglove SDK's own
encoder.
"""

from __future__ import annotations

import struct

import foxglove.messages as fm
import numpy as np
import pytest
from mcap.reader import make_reader

from logs.errors import ParameterError
from logs.foxglove_encoding import encode_arena_scene, encode_poses_in_frame
from logs.run import RunWriter, pose_topic

# ------------------------------------------------------------------ minimal protobuf wire decoder


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        if b < 0x80:
            return value, i
        shift += 7


def fields(buf: bytes) -> list[tuple[int, int, object]]:
    """(field number, wire type, value) of every field: varint → int, I64 → double, LEN → bytes."""
    out, i = [], 0
    while i < len(buf):
        key, i = _varint(buf, i)
        num, wt = key >> 3, key & 7
        if wt == 0:
            v, i = _varint(buf, i)
        elif wt == 1:
            (v,) = struct.unpack_from("<d", buf, i)
            i += 8
        elif wt == 2:
            n, i = _varint(buf, i)
            v = bytes(buf[i : i + n])
            i += n
        elif wt == 5:
            (v,) = struct.unpack_from("<f", buf, i)
            i += 4
        else:
            raise ValueError(f"wire type {wt}")
        out.append((num, wt, v))
    assert i == len(buf)
    return out


def first(buf: bytes, num: int, default=None):
    return next((v for n, _, v in fields(buf) if n == num), default)


def all_of(buf: bytes, num: int) -> list:
    return [v for n, _, v in fields(buf) if n == num]


def descriptor_messages(fds: bytes) -> dict[str, dict[str, tuple[int, int, str]]]:
    """message full name -> {field name: (number, type, type_name)} from a FileDescriptorSet."""
    out = {}
    for file_proto in all_of(fds, 1):
        package = first(file_proto, 2, b"").decode()
        for msg in all_of(file_proto, 4):
            name = f"{package}.{first(msg, 1).decode()}"
            out[name] = {
                first(f, 1).decode(): (first(f, 3), first(f, 5), first(f, 6, b"").decode()) for f in all_of(msg, 2)
            }
    return out


TYPE_DOUBLE, TYPE_STRING, TYPE_MESSAGE = 1, 9, 11


def decode_poses(data: bytes) -> tuple[tuple[int, int], str, np.ndarray]:
    ts = first(data, 1, b"")
    stamp = (first(ts, 1, 0), first(ts, 2, 0))
    frame = first(data, 2, b"").decode()
    poses = []
    for pose in all_of(data, 3):
        pos, ori = first(pose, 1, b""), first(pose, 2, b"")
        poses.append([first(pos, 1, 0.0), first(pos, 2, 0.0), first(pos, 3, 0.0),
                      first(ori, 1, 0.0), first(ori, 2, 0.0), first(ori, 3, 0.0), first(ori, 4, 0.0)])  # fmt: skip
    return stamp, frame, np.array(poses).reshape(-1, 7)


# ---------------------------------------------------------------------------------------- tests


def test_schema_field_numbers_match_the_encoder():
    """The stored FileDescriptorSet says what encode_poses_in_frame assumes."""
    msgs = descriptor_messages(bytes(fm.PosesInFrame.get_schema().data))
    assert msgs["foxglove.PosesInFrame"]["timestamp"][:2] == (1, TYPE_MESSAGE)
    assert msgs["foxglove.PosesInFrame"]["frame_id"][:2] == (2, TYPE_STRING)
    assert msgs["foxglove.PosesInFrame"]["poses"] == (3, TYPE_MESSAGE, ".foxglove.Pose")
    assert msgs["foxglove.Pose"]["position"] == (1, TYPE_MESSAGE, ".foxglove.Vector3")
    assert msgs["foxglove.Pose"]["orientation"] == (2, TYPE_MESSAGE, ".foxglove.Quaternion")
    assert {k: v[:2] for k, v in msgs["foxglove.Vector3"].items()} == {"x": (1, 1), "y": (2, 1), "z": (3, 1)}
    assert {k: v[:2] for k, v in msgs["foxglove.Quaternion"].items()} == {
        "x": (1, TYPE_DOUBLE), "y": (2, TYPE_DOUBLE), "z": (3, TYPE_DOUBLE), "w": (4, TYPE_DOUBLE)
    }  # fmt: skip


def test_encoder_equals_foxglove_sdk():
    rng = np.random.default_rng(4)
    x, y, h = rng.random(7), rng.random(7), rng.uniform(-np.pi, np.pi, 7)
    ours = encode_poses_in_frame(x, y, h, time_ns=12_300_000_001, frame_id="arena")
    sdk = fm.PosesInFrame(
        timestamp=fm.Timestamp(sec=12, nsec=300_000_001),
        frame_id="arena",
        poses=[
            fm.Pose(position=fm.Vector3(x=a, y=b), orientation=fm.Quaternion(z=np.sin(c / 2), w=np.cos(c / 2)))
            for a, b, c in zip(x, y, h)
        ],
    ).encode()
    assert ours == sdk


def test_pose_channels_decode_to_the_logged_poses(tmp_path, steps_factory, network):
    rows, _ = steps_factory(n_trials=3, n_steps=250, n_nodes=20, seed=9)
    rows["pos_x"][0] = 0.0  # an exact zero is written explicitly and still decodes as 0
    path = tmp_path / "r.mcap"
    with RunWriter(path, meta={}, network=network, block_size=100, arena=(0, 0, 1, 1), light=(1, 1)) as w:
        w.write_steps(rows)
    seen = {t: [] for t in range(3)}
    with open(path, "rb") as f:
        reader = make_reader(f)
        topics = [pose_topic(t) for t in range(3)]
        for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
            assert schema.name == "foxglove.PosesInFrame" and schema.encoding == "protobuf"
            assert channel.message_encoding == "protobuf"
            stamp, frame, poses = decode_poses(message.data)
            assert frame == "arena"
            assert stamp[0] * 10**9 + stamp[1] == message.log_time
            seen[int(channel.topic.split("/")[2])].append((message.log_time, poses))
    for t in range(3):
        mine = rows[rows["trial"] == t]
        poses = np.concatenate([p for _, p in seen[t]])
        np.testing.assert_array_equal(poses[:, 0], mine["pos_x"])
        np.testing.assert_array_equal(poses[:, 1], mine["pos_y"])
        assert (poses[:, [2, 3, 4]] == 0).all()
        np.testing.assert_allclose(2 * np.arctan2(poses[:, 5], poses[:, 6]), mine["heading"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.hypot(poses[:, 5], poses[:, 6]), 1.0, atol=1e-15)
        # a message per block of 100 rows, split where the trial changes; time = first step * dt
        first_steps = [round(lt / 1e8) for lt, _ in seen[t]]
        assert first_steps == sorted(first_steps) and first_steps[0] == 1


def test_arena_scene(tmp_path, network):
    path = tmp_path / "r.mcap"
    with RunWriter(path, meta={}, network=network, arena=(0, 0, 1, 1), light=(1, 1)):
        pass
    with open(path, "rb") as f:
        [(schema, channel, message)] = list(make_reader(f).iter_messages(topics=["/arena"]))
    assert schema.name == "foxglove.SceneUpdate" and channel.message_encoding == "protobuf"
    assert message.data == encode_arena_scene((0, 0, 1, 1), (1, 1))
    entities = all_of(message.data, 2)  # SceneUpdate.entities
    by_id = {first(e, 3).decode(): e for e in entities}  # SceneEntity.id
    assert set(by_id) == {"walls", "light"}
    assert all(first(e, 2).decode() == "arena" for e in entities)  # frame_id
    msgs = descriptor_messages(bytes(fm.SceneUpdate.get_schema().data))
    lines_field = msgs["foxglove.SceneEntity"]["lines"][0]
    points_field = msgs["foxglove.LinePrimitive"]["points"][0]
    corners = set()
    for line in all_of(by_id["walls"], lines_field):
        for pt in all_of(line, points_field):
            corners.add((first(pt, 1, 0.0), first(pt, 2, 0.0)))
    assert corners == {(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)}
    sphere = first(by_id["light"], msgs["foxglove.SceneEntity"]["spheres"][0])
    centre = first(first(sphere, msgs["foxglove.SpherePrimitive"]["pose"][0]), 1)
    assert (first(centre, 1), first(centre, 2)) == (1.0, 1.0)


def test_no_pose_channels_when_disabled(tmp_path, steps_factory, network):
    rows, _ = steps_factory(1, 10, 20)
    with RunWriter(tmp_path / "r.mcap", meta={}, network=network, poses=False, playback=False) as w:
        w.write_steps(rows)
    with open(tmp_path / "r.mcap", "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert topics == {"/meta", "/network", "/steps", "/trials"}
    with RunWriter(tmp_path / "p.mcap", meta={}, network=network, poses=False) as w:
        w.write_steps(rows)
    with open(tmp_path / "p.mcap", "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert topics == {"/meta", "/network", "/steps", "/trials", "/trial/0/pose", "/trial/0/state"}


@pytest.mark.parametrize("n", [0, 1])
def test_tiny_pose_messages(n):
    stamp, frame, poses = decode_poses(encode_poses_in_frame(np.full(n, 0.5), np.full(n, 0.25), np.zeros(n), time_ns=0, frame_id="f"))
    assert frame == "f" and poses.shape == (n, 7)
    if n:
        assert poses[0].tolist() == [0.5, 0.25, 0, 0, 0, 0, 1]


def test_pose_stride(tmp_path, steps_factory, network):
    rows, _ = steps_factory(n_trials=2, n_steps=23, n_nodes=20)
    with RunWriter(tmp_path / "r.mcap", meta={}, network=network, block_size=10, pose_stride=4) as w:
        w.write_steps(rows)
    with open(tmp_path / "r.mcap", "rb") as f:
        msgs = list(make_reader(f).iter_messages(topics=[pose_topic(1)], log_time_order=False))
    xs = np.concatenate([decode_poses(m.data)[2][:, 0] for _, _, m in msgs])
    mine = rows[rows["trial"] == 1]
    np.testing.assert_array_equal(xs, mine["pos_x"][::4])  # steps 1, 5, 9, ..., 21
    assert [m.log_time for _, _, m in msgs] == [1 * 10**8, 9 * 10**8, 21 * 10**8]  # blocks start at steps 1, 8, 18
    with pytest.raises(ParameterError, match="The 'pose_stride' parameter must be a positive integer; got 0"):
        RunWriter(tmp_path / "s.mcap", meta={}, network=network, pose_stride=0)
