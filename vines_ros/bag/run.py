"""A recorded vines run, ready for the backbone analysis: :class:`RunAssembler` collects the
decoded messages and checks the samples; :func:`read_run` feeds it from a verified bag,
decoding the analysed topics straight from their CDR bytes
(:data:`~vines_ros.bag.cdr_views.CDR_VIEWS`). The live analyzer reads its own bag back the
same way once it is closed."""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from vines_msgs_py import topics
from vines_msgs_py.excitation import ExcitationSegment, segment_from_fields
from vines_msgs_py.params import RigParameters
from vines_ros.bag.cdr_views import cdr_decoders
from vines_ros.bag.errors import BagError, NotAVinesRunError
from vines_ros.bag.mcap_records import McapChannel
from vines_ros.bag.reading import scan_bag
from vines_ros.bag.scan import seconds_text

if TYPE_CHECKING:
    from vines_decay_analyzer.extraction import DecayData

SAME_INSTANT = 1e-9
"""Times closer than this [s] are one instant: a sample time and a control instant come from
different float64 expressions (t0 + k / rate, t0 + n Tc) and may differ in the last bit."""
GRID_TOLERANCE = 1.5e-9
"""How far [s] a sample time may lie from its grid time t0 + k / sample_rate (float64
rounding of the two expressions; the plant writes the grid times themselves)."""
SAMPLE_FIELDS = topics.SAMPLE_COLUMNS
INCOMPLETE_WARNING = (
    "the recording stops before the run's end (no end record of the plant): the recorder "
    "was stopped early or the bag was salvaged, so the decay may be cut short"
)


class RunAssembler:
    """Collects decoded vines messages and builds the :class:`DecayData` of the run.

    Feed it messages as decoded by ``vines_msgs_py.topics`` (rclpy or rosbags objects, or
    the CDR views of :mod:`vines_ros.bag.cdr_views`): the description, state samples, and
    plant events (``impact`` and ``excitation``). The base displacement e at the samples is
    evaluated from the applied excitation segments (exact float64 fields of the
    ``excitation`` events; behind a shaker they are its output, transient and ring-down
    included: docs/actuator.md), the release instant is the start of the zero-amplitude segment
    that ends the forcing, and G is the last forcing amplitude over eps b (3).
    :meth:`decay_data` checks the samples (finite, increasing, on the scene's sample grid)
    and that the run has what an analysis needs.
    """

    def __init__(self) -> None:
        self.description: dict[str, Any] | None = None
        self._blocks: list[np.ndarray] = []  # (k, 6) arrays in SAMPLE_FIELDS order
        self._true_blocks: list[np.ndarray] = []  # the same of the ground truth
        self.impacts: list[dict[str, float]] = []
        self.segments: list[ExcitationSegment] = []
        self.plant_events = 0
        self.plant_ended = False
        """Whether the plant's ``end`` record is in the recording (the run's own end)."""

    def add(self, topic: str, msg: Any) -> None:
        """Decode and keep ``msg`` if it matters for the analysis; :class:`BagError` if it does
        not follow docs/interfaces.md."""
        try:
            self._add(topic, msg)
        except (ValueError, KeyError, IndexError, TypeError) as exc:  # a decode_* check failed
            raise BagError(f"a {topic} message does not follow docs/interfaces.md: {exc}") from None

    def _add(self, topic: str, msg: Any) -> None:
        if topic == topics.DESCRIPTION.name:
            description = topics.decode_description(msg)
            if not isinstance(description, dict):
                raise ValueError("the description is not a JSON object")
            self.description = description
        elif topic == topics.SAMPLES.name:
            self._blocks.append(np.array(topics.decode_samples(msg), dtype=float))
        elif topic == topics.TRUE_SAMPLES.name:
            self._true_blocks.append(np.array(topics.decode_samples(msg), dtype=float))
        elif topic == topics.PLANT_EVENTS.name:
            self.plant_events += 1
            record = topics.decode_record(msg)
            self.plant_ended = self.plant_ended or record.kind == topics.END_EVENT
            if record.kind not in ("impact", "excitation"):
                return
            bad = [name for name, value in record.fields.items() if not math.isfinite(value)]
            if bad:
                raise ValueError(f"{record.kind} event field {bad[0]} is not finite")
            fields = record.fields
            if record.kind == "impact":
                self.impacts.append(fields)
            else:
                # a shaker's base segment carries its transient too (docs/actuator.md)
                self.segments.append(segment_from_fields(fields))

    @staticmethod
    def _joined(blocks: list[np.ndarray]) -> np.ndarray:
        if len(blocks) != 1:
            empty = np.empty((0, len(SAMPLE_FIELDS)))
            blocks[:] = [np.concatenate(blocks) if blocks else empty]
        return blocks[0]

    def sample_values(self) -> np.ndarray:
        """Every sample in arrival order, an (n, 6) array in ``SAMPLE_COLUMNS`` order."""
        return self._joined(self._blocks)

    @property
    def samples(self) -> list[topics.JointSample]:
        """The state samples as ``JointSample`` tuples (arrival order)."""
        return [topics.JointSample(*row) for row in self.sample_values().tolist()]

    def rig(self) -> RigParameters:
        if self.description is None or "rig" not in self.description:
            raise NotAVinesRunError(
                "no rig description (/vines/rig/description): not a vines recording"
            )
        return RigParameters.from_mapping(self.description["rig"])

    def _scene(self, *keys: str) -> Any:
        """A value of the description's scene (None where a key is absent)."""
        value: Any = (self.description or {}).get("scene")
        for key in keys:
            value = value.get(key) if isinstance(value, dict) else None
        return value

    def _segments(self) -> list[ExcitationSegment]:
        return sorted(self.segments, key=lambda seg: seg.t_start)

    def _driven(self) -> bool:
        """Whether the scene drives the rig (then the bag must hold forcing and a release);
        the scene schema's default mode is ``free``."""
        mode = self._scene("excitation", "mode") or "free"
        level = self._scene("excitation", "G") or self._scene("excitation", "E") or 0
        return mode == "pll" or (mode == "fixed" and level != 0)

    def _release_and_forcing(self) -> tuple[float | None, ExcitationSegment | None]:
        """(release instant, the forcing segment before it); (None, None) for a free decay."""
        segments = self._segments()
        forced = [i for i, seg in enumerate(segments) if seg.amplitude != 0.0]
        if not forced:
            if self._driven():
                raise NotAVinesRunError(
                    f"no forcing recorded: the scene drives the rig (excitation.mode "
                    f"{self._scene('excitation', 'mode')}) but {topics.PLANT_EVENTS.name} "
                    "holds no excitation event with a non-zero amplitude"
                )
            return None, None
        last = forced[-1]
        if last == len(segments) - 1:
            raise NotAVinesRunError(
                "no release: the excitation is still on at the end of the recording "
                f"(last segment from t = {segments[last].t_start:.6g} s)"
            )
        return segments[last + 1].t_start, segments[last]

    def base_displacement(self, t: np.ndarray) -> np.ndarray:
        """e [m] at the sample times ``t`` from the applied excitation segments (0 before)."""
        segments = self._segments()
        starts = np.array([seg.t_start for seg in segments])
        # A sample at a control instant t_n is taken before the segment from t_n applies
        # (docs/architecture.md), whatever the last bit of either time.
        which = np.searchsorted(starts, np.asarray(t) - SAME_INSTANT, side="right") - 1
        return np.array(
            [segments[i].value(ti) if i >= 0 else 0.0 for i, ti in zip(which, t, strict=True)]
        )

    def check_samples(self, values: np.ndarray) -> None:
        """:class:`BagError` naming the first sample (in arrival order) that is not finite,
        does not follow its predecessor in time, or lies off the scene's sample grid."""
        where = topics.SAMPLES.name
        t = values[:, 0]
        finite = np.isfinite(values)
        if not finite.all():
            i, j = np.argwhere(~finite)[0]
            raise BagError(
                f"{where}: the sample at t = {t[i]:.9f} s is not finite "
                f"({SAMPLE_FIELDS[j]} = {values[i, j]})"
            )
        back = np.flatnonzero(np.diff(t) <= 0.0)
        if back.size:
            i = back[0] + 1
            raise BagError(
                f"{where}: the sample at t = {t[i]:.9f} s follows one at "
                f"t = {t[i - 1]:.9f} s: sample times must increase"
            )
        rate, t0 = self._scene("output", "sample_rate"), (self.description or {}).get("t0", 0.0)
        if not (isinstance(rate, int | float) and rate > 0 and isinstance(t0, int | float)):
            return  # the description does not say: no grid to check against
        grid = t0 + np.rint((t - t0) * rate) / rate
        off = np.flatnonzero(np.abs(t - grid) > GRID_TOLERANCE)
        if off.size:
            i = off[0]
            raise BagError(
                f"{where}: the sample at t = {t[i]:.9f} s is off the {rate:g} Hz "
                f"sample grid from t0 = {t0:g} s (nearest grid time "
                f"{grid[i]:.9f} s)"
            )

    def decay_data(self) -> DecayData:
        """The run as :class:`~vines_decay_analyzer.extraction.DecayData`."""
        from vines_decay_analyzer.extraction import DecayData, Impacts

        rig = self.rig()
        if self.plant_events and not self.plant_ended:
            warnings.warn(INCOMPLETE_WARNING, stacklevel=2)
        if self.plant_events == 0:
            raise NotAVinesRunError(
                f"no plant events ({topics.PLANT_EVENTS.name}): the excitation, the release "
                "and the impacts of the run are unknown"
            )
        values = self.sample_values()
        if len(values) < 3:
            raise NotAVinesRunError(
                f"only {len(values)} samples ({topics.SAMPLES.name}): nothing to analyse"
            )
        self.check_samples(values)
        t = values[:, 0]
        release, forcing = self._release_and_forcing()
        impacts = sorted(self.impacts, key=lambda f: f["t"])
        return DecayData(
            rig=rig,
            t=t,
            q1=values[:, 1],
            q1_dot=values[:, 2],
            q2=values[:, 3],
            q2_dot=values[:, 4],
            e=self.base_displacement(t),
            impacts=Impacts(
                t=[f["t"] for f in impacts],
                wall=[f["wall"] for f in impacts],
                rel_vel_before=[f["rel_vel_before"] for f in impacts],
                rel_vel_after=[f["rel_vel_after"] for f in impacts],
            ),
            release_time=release,
            G=None if forcing is None else float(rig.G_from_E(abs(forcing.amplitude))),
            forcing_Omega=None if forcing is None else forcing.omega / rig.omega0,
            noise=self.sensor_noise(),
        )

    def ground_truth_data(self) -> DecayData | None:
        """:meth:`decay_data` with the recorded exact state (``/vines/plant/true_samples``,
        docs/sensors.md) in place of the measured one; None if the bag has none."""
        from dataclasses import replace

        if not self._true_blocks:
            return None
        data = self.decay_data()
        truth = self._joined(self._true_blocks)
        if truth.shape[0] != data.t.size or not np.array_equal(truth[:, 0], data.t):
            raise BagError(
                f"{topics.TRUE_SAMPLES.name}: {truth.shape[0]} samples whose times are not "
                f"those of the {data.t.size} samples (one per sample, same times)"
            )
        q1, q1_dot, q2, q2_dot = (truth[:, k] for k in range(1, 5))
        return replace(data, q1=q1, q1_dot=q1_dot, q2=q2, q2_dot=q2_dot, noise=None)

    def sensor_noise(self) -> dict[str, float] | None:
        """White-noise RMS per measured channel (SI) of the description's ``sensors`` (a
        quantization step Δ counts as noise of RMS Δ/√12); None for an exact chain."""
        from vines_msgs_py.sensors import CHANNELS, SensorSettingsError, parse_sensors_section

        try:
            sensors = parse_sensors_section(self._scene("sensors"))
        except SensorSettingsError as exc:
            raise BagError(f"{topics.DESCRIPTION.name}: the scene's sensors: {exc}") from None
        noise = {name: sensors.error_rms(name) for name in CHANNELS}
        return noise if any(noise.values()) else None


ANALYSED = {
    t.name: t
    for t in (topics.DESCRIPTION, topics.SAMPLES, topics.TRUE_SAMPLES, topics.PLANT_EVENTS)
}
FORMER_STATE_TOPIC = "/vines/plant/state"
"""Per-sample JointStates, the samples' layout before batched samples (2026-12-17)."""
ANALYSED_TOPICS = tuple(ANALYSED)


def _check_channel(channel: McapChannel, path: str | Path) -> None:
    """:class:`NotAVinesRunError` for an analysed topic recorded with another type."""
    expected = ANALYSED[channel.topic]
    if channel.msgtype != expected.type_name or channel.message_encoding != "cdr":
        raise NotAVinesRunError(
            f"bag {path}: {channel.topic} is recorded as {channel.msgtype or 'no type'} "
            f"({channel.message_encoding or 'no encoding'}), not {expected.type_name} (cdr): "
            "not a vines recording"
        )


def read_run(path: str | Path) -> RunAssembler:
    """Decode the analysed topics of a verified bag; :class:`NotAVinesRunError` if it has
    none of them or holds one with another message type, :class:`BrokenBagError` for damage.

    Messages are read in file order (the order they arrived at the recorder) and decoded
    from their CDR bytes by :data:`~vines_ros.bag.cdr_views.CDR_VIEWS`."""
    run = RunAssembler()
    checked: set[int] = set()
    decoders = cdr_decoders()

    def add(channel: McapChannel, log_time: int, data: bytes) -> None:
        if channel.topic not in ANALYSED:
            return
        if channel.id not in checked:
            _check_channel(channel, path)
            checked.add(channel.id)
        try:
            try:
                msg = decoders[channel.msgtype](data)
            except (ValueError, UnicodeDecodeError) as exc:
                raise BagError(f"a {channel.topic} message does not decode: {exc}") from None
            run.add(channel.topic, msg)
        except BagError as exc:
            raise BagError(f"bag {path}: {exc} (log time {seconds_text(log_time)} s)") from None

    _, scans = scan_bag(path, add)
    channels = [c for scan in scans for c in scan.channels.values()]
    for channel in channels:
        if channel.topic in ANALYSED:
            _check_channel(channel, path)
    if any(c.topic == FORMER_STATE_TOPIC for c in channels) and not run.sample_values().size:
        raise NotAVinesRunError(
            f"bag {path} holds its samples on {FORMER_STATE_TOPIC} (one JointState per "
            f"sample), the layout before {topics.SAMPLES.name}: record the run again"
        )
    if not any(c.topic in ANALYSED for c in channels):
        found = sorted({c.topic for c in channels}) or ["none"]
        raise NotAVinesRunError(
            f"bag {path} has none of the vines topics {', '.join(ANALYSED_TOPICS)} "
            f"(topics found: {', '.join(found)})"
        )
    return run
