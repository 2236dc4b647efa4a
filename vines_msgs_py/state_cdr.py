"""State samples as serialized JointState messages, built in bulk with numpy.

The state topics carry one JointState per sample (:func:`vines_msgs_py.topics.encode_state`
gives the layout). Building and serializing a message object in Python costs about 70 µs;
publishing bytes that are already serialized about 18 µs (docs/benchmarks.md). For a given
run id every state message has the same size and layout, so the samples of one control
interval are written into one numpy array of fixed-size records and published row by row.

The template of a run's state message is written by :class:`vines_msgs_py.cdr.CdrWriter`
(little-endian CDR as rclpy writes it).
"""

from __future__ import annotations

import functools

import numpy as np

from vines_msgs_py.cdr import CdrWriter
from vines_msgs_py.topics import JOINT_NAMES, NS_PER_S

STATE_COLUMNS = ("q1", "q2", "q1_dot", "q2_dot", "base_force", "particle_effort")
"""The doubles of a state message in wire order: position, velocity, effort (2 each)."""


@functools.cache
def state_record_dtype(run_id: str) -> tuple[np.dtype, bytes]:
    """The numpy record type of one serialized state message of run ``run_id`` (fields
    ``sec``, ``nanosec`` and :data:`STATE_COLUMNS` at their wire offsets) and its template
    (header, frame id, joint names and the sequence counts filled in)."""
    writer = CdrWriter()
    writer.int32(0, "sec")  # header.stamp, a builtin_interfaces/Time
    writer.uint32(0, "nanosec")
    writer.string(run_id)  # header.frame_id
    writer.uint32(len(JOINT_NAMES))
    for name in JOINT_NAMES:
        writer.string(name)
    for pair in (STATE_COLUMNS[0:2], STATE_COLUMNS[2:4], STATE_COLUMNS[4:6]):
        writer.float64s((0.0, 0.0), names=pair)
    fields: dict[str, tuple[np.dtype, int]] = {"sec": (np.dtype("<i4"), writer.offsets["sec"])}
    fields["nanosec"] = (np.dtype("<u4"), writer.offsets["nanosec"])
    fields.update({name: (np.dtype("<f8"), writer.offsets[name]) for name in STATE_COLUMNS})
    dtype = np.dtype(
        {
            "names": list(fields),
            "formats": [f[0] for f in fields.values()],
            "offsets": [f[1] for f in fields.values()],
            "itemsize": len(writer.data),
        }
    )
    return dtype, bytes(writer.data)


def serialize_states(
    run_id: str,
    t: np.ndarray,
    q1: np.ndarray,
    q1_dot: np.ndarray,
    q2: np.ndarray,
    q2_dot: np.ndarray,
    base_force: np.ndarray,
) -> list[bytes]:
    """One serialized JointState per sample, as ``encode_state`` + rclpy would give (stamps
    rounded to the nearest ns like :func:`vines_msgs_py.topics.stamp_fields`)."""
    dtype, template = state_record_dtype(run_id)
    n = len(t)
    buffer = np.frombuffer(template * n, dtype=np.uint8).copy()  # the bytes, padding included
    records = buffer.view(dtype)
    total_ns = np.round(np.asarray(t, dtype=np.float64) * NS_PER_S).astype(np.int64)
    records["sec"], records["nanosec"] = np.divmod(total_ns, NS_PER_S)
    columns = {"q1": q1, "q2": q2, "q1_dot": q1_dot, "q2_dot": q2_dot, "base_force": base_force}
    for name, values in columns.items():
        records[name] = values
    records["particle_effort"] = 0.0
    data = buffer.tobytes()
    size = dtype.itemsize
    return [data[i : i + size] for i in range(0, n * size, size)]
