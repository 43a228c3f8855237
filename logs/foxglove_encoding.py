"""Foxglove standard-schema messages, encoded to protobuf bytes for a plain MCAP writer.

Foxglove Studio draws ``foxglove.PosesInFrame`` and ``foxglove.SceneUpdate`` messages in its 3D
panel without custom code.  Building one ``foxglove.messages.Pose`` object per robot step costs
about 0.75 µs, too slow for logging at millions of steps per second, so
:func:`encode_poses_in_frame` writes the protobuf wire format of the repeated ``poses`` field with
numpy, one fixed-size 42-byte record per pose:

=======  ===========================================================
bytes    content
=======  ===========================================================
2        ``poses`` (field 3, length-delimited), length 40
2        ``position`` (field 1 of Pose, length-delimited), length 18
1 + 8    ``position.x`` (field 1, double)
1 + 8    ``position.y`` (field 2, double)
2        ``orientation`` (field 2 of Pose, length-delimited), length 18
1 + 8    ``orientation.z`` (field 3, double) = sin(heading / 2)
1 + 8    ``orientation.w`` (field 4, double) = cos(heading / 2)
=======  ===========================================================

``position.z`` and ``orientation.x/y`` are zero and omitted, as proto3 allows.  The message head
(timestamp and frame id) is encoded by ``foxglove.messages.PosesInFrame`` itself; protobuf lets
the repeated field follow it by plain concatenation.  Tests check the bytes against the foxglove
SDK's own encoder.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from logs.packed import PackedMessages

__all__ = [
    "POSES_IN_FRAME_SCHEMA",
    "SCENE_UPDATE_SCHEMA",
    "ProtobufSchema",
    "encode_poses_in_frame",
    "PoseInFrameEncoder",
    "encode_arena_scene",
    "poses_schema",
    "pose_schema",
    "scene_update_schema",
]

_POSE_RECORD = np.dtype(
    [
        ("tag_pose", "u1"), ("len_pose", "u1"),
        ("tag_pos", "u1"), ("len_pos", "u1"),
        ("tag_x", "u1"), ("x", "<f8"),
        ("tag_y", "u1"), ("y", "<f8"),
        ("tag_ori", "u1"), ("len_ori", "u1"),
        ("tag_qz", "u1"), ("qz", "<f8"),
        ("tag_qw", "u1"), ("qw", "<f8"),
    ]
)  # fmt: skip
assert _POSE_RECORD.itemsize == 42

_POSE_TEMPLATE = np.zeros((), _POSE_RECORD)
for _field, _value in {
    "tag_pose": (3 << 3) | 2, "len_pose": 40,
    "tag_pos": (1 << 3) | 2, "len_pos": 18, "tag_x": (1 << 3) | 1, "tag_y": (2 << 3) | 1,
    "tag_ori": (2 << 3) | 2, "len_ori": 18, "tag_qz": (3 << 3) | 1, "tag_qw": (4 << 3) | 1,
}.items():  # fmt: skip
    _POSE_TEMPLATE[_field] = _value


class ProtobufSchema:
    """A protobuf schema record: ``name`` (e.g. ``"foxglove.PosesInFrame"``), ``encoding`` and ``data``.

    ``data`` is the serialized ``google.protobuf.FileDescriptorSet`` that the MCAP schema record
    carries, as the foxglove SDK provides it.
    """

    __slots__ = ("name", "encoding", "data")

    def __init__(self, name: str, encoding: str, data: bytes) -> None:
        self.name = name
        self.encoding = encoding
        self.data = data

    def __repr__(self) -> str:
        return f"ProtobufSchema(name={self.name!r}, encoding={self.encoding!r}, {len(self.data)} bytes)"


def _foxglove_schema(cls_name: str) -> ProtobufSchema:
    import foxglove.messages as fm

    schema = getattr(fm, cls_name).get_schema()
    return ProtobufSchema(schema.name, schema.encoding, bytes(schema.data))


def poses_schema() -> ProtobufSchema:
    """The ``foxglove.PosesInFrame`` schema (protobuf ``FileDescriptorSet``) from the foxglove SDK."""
    return _foxglove_schema("PosesInFrame")


def pose_schema() -> ProtobufSchema:
    """The ``foxglove.PoseInFrame`` schema (protobuf ``FileDescriptorSet``) from the foxglove SDK."""
    return _foxglove_schema("PoseInFrame")


def scene_update_schema() -> ProtobufSchema:
    """The ``foxglove.SceneUpdate`` schema (protobuf ``FileDescriptorSet``) from the foxglove SDK."""
    return _foxglove_schema("SceneUpdate")


POSES_IN_FRAME_SCHEMA = "foxglove.PosesInFrame"
POSE_IN_FRAME_SCHEMA = "foxglove.PoseInFrame"
SCENE_UPDATE_SCHEMA = "foxglove.SceneUpdate"


def _timestamp(time_ns: int):
    import foxglove.messages as fm

    sec, nsec = divmod(int(time_ns), 1_000_000_000)
    return fm.Timestamp(sec=sec, nsec=nsec)


def encode_poses_in_frame(
    x: np.ndarray,
    y: np.ndarray,
    heading: np.ndarray,
    *,
    time_ns: int,
    frame_id: str = "arena",
) -> bytes:
    """Encode planar poses as one ``foxglove.PosesInFrame`` protobuf message.

    Parameters
    ----------
    x, y : ndarray of shape (n,), dtype=float
        Positions in metres (``z`` = 0).
    heading : ndarray of shape (n,), dtype=float
        Heading in radians, counter-clockwise from +x; encoded as a rotation about +z.
    time_ns : int
        The message's ``timestamp`` in nanoseconds.
    frame_id : str, default="arena"
        The frame the poses are given in.

    Returns
    -------
    bytes
        The serialized message.

    Examples
    --------
    >>> import numpy as np
    >>> len(encode_poses_in_frame(np.zeros(3), np.zeros(3), np.zeros(3), time_ns=0, frame_id="a"))
    131
    """
    import foxglove.messages as fm

    head = fm.PosesInFrame(timestamp=_timestamp(time_ns), frame_id=frame_id).encode()
    return head + _pose_records(x, y, heading).tobytes()


def _pose_records(x: np.ndarray, y: np.ndarray, heading: np.ndarray) -> np.ndarray:
    rec = np.empty(len(x), _POSE_RECORD)
    rec[...] = _POSE_TEMPLATE
    rec["x"] = x
    rec["y"] = y
    half = np.multiply(heading, 0.5)
    rec["qz"] = np.sin(half)
    rec["qw"] = np.cos(half)
    return rec


def _varints(values: np.ndarray, tag: int) -> tuple[np.ndarray, np.ndarray]:
    """Protobuf fields ``tag`` + varint of each value, omitted where the value is 0 (proto3).

    Returns an (n, 11) uint8 matrix and the valid length of each row (0, or 2..11).
    """
    v = np.asarray(values, dtype=np.uint64)
    n = v.size
    nz = v > 0
    nbytes = np.zeros(n, np.int64)  # 7-bit groups up to the highest non-zero one
    for j in range(10):
        nbytes += (v >> np.uint64(7 * j)) > 0
    out = np.zeros((n, 11), np.uint8)
    out[:, 0] = tag
    for j in range(10):
        group = ((v >> np.uint64(7 * j)) & np.uint64(0x7F)).astype(np.uint8)
        out[:, j + 1] = group | np.where(j + 1 < nbytes, 0x80, 0).astype(np.uint8)
    return out, np.where(nz, nbytes + 1, 0)


class PoseInFrameEncoder:
    """Encode planar poses as one ``foxglove.PoseInFrame`` message each, a block at a time, with numpy.

    ``PoseInFrame`` has the fields of ``PosesInFrame`` with a single ``pose`` (field 3) instead of
    the repeated ``poses`` (also field 3), so a message is its head (``timestamp``, field 1: seconds
    and nanoseconds as varints, each omitted when 0; ``frame_id``, field 2) followed by one 42-byte
    pose record of :func:`encode_poses_in_frame`.  Tests check the bytes against the foxglove SDK.

    Parameters
    ----------
    frame_id : str, default="arena"
        The frame the poses are given in.

    Examples
    --------
    >>> import numpy as np
    >>> packed = PoseInFrameEncoder().encode(np.zeros(2), np.zeros(2), np.zeros(2), np.array([0, 100_000_000]))
    >>> packed.lengths.tolist()
    [51, 56]
    """

    def __init__(self, frame_id: str = "arena") -> None:
        self.frame_id = str(frame_id)
        frame = self.frame_id.encode()
        if len(frame) > 127:
            raise ValueError(f"The 'frame_id' must be at most 127 bytes; got {len(frame)}.")
        self._frame = np.frombuffer(bytes([0x12, len(frame)]) + frame if frame else b"", np.uint8)

    def encode(self, x: np.ndarray, y: np.ndarray, heading: np.ndarray, time_ns: np.ndarray):
        """One serialized ``foxglove.PoseInFrame`` per pose.

        Parameters
        ----------
        x, y : ndarray of shape (n,), dtype=float
            Positions in metres (``z`` = 0).
        heading : ndarray of shape (n,), dtype=float
            Heading in radians, counter-clockwise from +x.
        time_ns : ndarray of shape (n,), integer
            Each message's ``timestamp`` in nanoseconds.

        Returns
        -------
        logs.packed.PackedMessages
            The n messages end to end, and their lengths.
        """
        t = np.asarray(time_ns, dtype=np.uint64)
        n = t.size
        sec, nsec = t // np.uint64(1_000_000_000), t % np.uint64(1_000_000_000)
        sec_b, sec_n = _varints(sec, (1 << 3) | 0)
        nsec_b, nsec_n = _varints(nsec, (2 << 3) | 0)
        frame = self._frame
        width = 2 + 11 + 11 + frame.size + _POSE_RECORD.itemsize
        m = np.zeros((n, width), np.uint8)
        keep = np.zeros((n, width), bool)
        m[:, 0] = (1 << 3) | 2
        m[:, 1] = (sec_n + nsec_n).astype(np.uint8)
        keep[:, :2] = True
        col = np.arange(11)
        m[:, 2:13] = sec_b
        keep[:, 2:13] = col < sec_n[:, None]
        m[:, 13:24] = nsec_b
        keep[:, 13:24] = col < nsec_n[:, None]
        c = 24
        m[:, c : c + frame.size] = frame
        keep[:, c:] = True
        m[:, c + frame.size :] = _pose_records(x, y, heading).view(np.uint8).reshape(n, -1)
        return PackedMessages(m[keep], keep.sum(axis=1).astype(np.int64))


def encode_arena_scene(
    arena: Sequence[float],
    light: Sequence[float] | None = None,
    *,
    time_ns: int = 0,
    frame_id: str = "arena",
    wall_height: float = 0.05,
    light_diameter: float = 0.04,
) -> bytes:
    """Encode the arena walls (and the light) as one ``foxglove.SceneUpdate`` protobuf message.

    Parameters
    ----------
    arena : sequence of 4 floats
        ``(xmin, ymin, xmax, ymax)`` of the walls, in metres.
    light : sequence of 2 floats, optional
        ``(x, y)`` of the point light, drawn as a yellow sphere.
    time_ns : int, default=0
        The entities' timestamp in nanoseconds.
    frame_id : str, default="arena"
        The frame the scene is given in.
    wall_height : float, default=0.05
        Height at which the wall outline is drawn (a second outline is drawn at 0).
    light_diameter : float, default=0.04
        Diameter of the light's sphere.

    Returns
    -------
    bytes
        The serialized message.
    """
    import foxglove.messages as fm

    xmin, ymin, xmax, ymax = (float(v) for v in arena)
    ts = _timestamp(time_ns)
    corners = [(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax), (xmin, ymin)]
    lines = [
        fm.LinePrimitive(
            type=fm.LinePrimitiveLineType.LineStrip,
            pose=fm.Pose(position=fm.Vector3(x=0.0, y=0.0, z=0.0), orientation=fm.Quaternion(w=1.0)),
            thickness=2.0,
            scale_invariant=True,
            points=[fm.Point3(x=cx, y=cy, z=z) for cx, cy in corners],
            color=fm.Color(r=0.6, g=0.6, b=0.6, a=1.0),
        )
        for z in (0.0, float(wall_height))
    ]
    entities = [
        fm.SceneEntity(timestamp=ts, frame_id=frame_id, id="walls", lines=lines, frame_locked=True)
    ]
    if light is not None:
        lx, ly = (float(v) for v in light)
        d = float(light_diameter)
        entities.append(
            fm.SceneEntity(
                timestamp=ts,
                frame_id=frame_id,
                id="light",
                frame_locked=True,
                spheres=[
                    fm.SpherePrimitive(
                        pose=fm.Pose(position=fm.Vector3(x=lx, y=ly, z=d / 2), orientation=fm.Quaternion(w=1.0)),
                        size=fm.Vector3(x=d, y=d, z=d),
                        color=fm.Color(r=1.0, g=0.85, b=0.1, a=1.0),
                    )
                ],
            )
        )
    return fm.SceneUpdate(entities=entities).encode()
