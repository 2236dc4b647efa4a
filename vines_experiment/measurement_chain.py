"""The measurement chain between the plant and everything that reads it (issue 11, the
scene's ``sensors:`` section; docs/sensors.md).

Per channel (q1, q1_dot, q2, q2_dot, SI) white Gaussian noise of a given RMS, then a
quantizer (the noise is added before the quantizer, as in a real ADC: ``step *
round(x / step)``, round half to even), and one acquisition delay d for every channel: the
value reported at time t is the plant's state at t - d, taken exactly from the plant (the
delayed times are sample times of the plant's own advance, never interpolated). Before the
start (t - d < t0) the chain reports the initial state: its delay line starts filled with it.

The plant's own state is never touched. The chain acts on two streams, each with its own
PCG64 generator seeded from ``SeedSequence(seed, spawn_key=(stream,))``:

* stream :data:`MEASUREMENT_STREAM` (0): the controller's input, one value per control
  instant t_n (n = 0, 1, ... as the controller asks for them);
* stream :data:`SAMPLE_STREAM` (1): the output samples at ``output.sample_rate`` (grid
  index k = 0, 1, ...), what samples.csv and ``/vines/plant/samples`` carry.

Within a stream, each instant draws one standard normal per noisy channel, in the order q1,
q1_dot, q2, q2_dot (channels without noise draw nothing): instant-major, so a block of
instants draws exactly what the same instants draw one by one. Every sample of the grid is
drawn whether it is published or not, and every measurement the controller reads; so the
same seed gives the same noise headless and over ROS (lock-step), bit for bit on one machine.

With ``sensors`` exact (:attr:`SensorSettings.exact`) there is no chain at all
(:func:`for_scene` returns None): the driver passes the plant's state through as before.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from vines_experiment.sampling import SampleGrid
from vines_msgs_py.sensors import CHANNELS, SensorSettings
from vines_msgs_py.state import PlantState, Samples
from vines_rig_sim import ImpactPlant
from vines_rig_sim.phases import SCALAR_SAMPLES

MEASUREMENT_STREAM = 0
"""Stream of the controller's measurements at the control instants."""
SAMPLE_STREAM = 1
"""Stream of the output samples (samples.csv, /vines/plant/samples)."""


def stream_generator(seed: int, stream: int) -> np.random.Generator:
    """The generator of ``stream`` for ``seed``: PCG64 from ``SeedSequence(seed,
    spawn_key=(stream,))`` (the stream-th child of ``SeedSequence(seed)``)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(stream,))))


def _advance_sampled(plant: ImpactPlant, t_end: float, times: np.ndarray, n_truth: int) -> Samples:
    """``plant.advance_to(t_end, times)``, with the exact samples bit for bit what the plant
    gives for the ``n_truth`` grid times alone. The plant evaluates a call's samples by a
    scalar closed form up to SCALAR_SAMPLES of them and vectorized above (the same formula,
    last bits apart); each sample's value depends only on that choice. So when the extra
    times would switch a call to the vectorized form, the advance is split into calls of at
    most SCALAR_SAMPLES times (the plant's flow does not depend on where a call ends)."""
    if n_truth > SCALAR_SAMPLES or len(times) <= SCALAR_SAMPLES:
        return plant.advance_to(t_end, times)
    parts = []
    for start in range(0, len(times), SCALAR_SAMPLES):
        chunk = times[start : start + SCALAR_SAMPLES]
        last = start + SCALAR_SAMPLES >= len(times)
        parts.append(plant.advance_to(t_end if last else float(chunk[-1]), chunk))
    return Samples.concatenate(parts)


class ChannelErrors:
    """Noise, then quantization, of the four channels for one stream."""

    def __init__(self, settings: SensorSettings, stream: int) -> None:
        self.rng = stream_generator(settings.seed, stream)
        noise = settings.noise
        self.noisy = [i for i, name in enumerate(CHANNELS) if getattr(noise, name) > 0.0]
        self.sigma = [getattr(noise, CHANNELS[i]) for i in self.noisy]
        self._sigma_column = np.array(self.sigma).reshape(-1, 1)
        # the rows a block changes: all four as a slice (no fancy indexing), else a list
        self._noisy_rows = slice(None) if len(self.noisy) == len(CHANNELS) else self.noisy
        steps = settings.quantization
        self.steps = [(i, getattr(steps, n)) for i, n in enumerate(CHANNELS) if getattr(steps, n)]
        self._step_rows = [i for i, _ in self.steps]
        self._step_column = np.array([step for _, step in self.steps]).reshape(-1, 1)

    def one(self, values: list[float]) -> list[float]:
        """One instant: ``values`` (q1, q1_dot, q2, q2_dot) with its errors (a new list)."""
        out = list(values)
        if self.noisy:
            draws = self.rng.standard_normal(len(self.noisy)).tolist()
            for i, sigma, z in zip(self.noisy, self.sigma, draws, strict=True):
                out[i] = out[i] + sigma * z
        for i, step in self.steps:
            out[i] = step * round(out[i] / step)
        return out

    def block(self, values: np.ndarray) -> np.ndarray:
        """Instants in order: ``values`` (4, count), rows q1 .. q2_dot, changed in place."""
        count = values.shape[1]
        if self.noisy and count:
            draws = self.rng.standard_normal((count, len(self.noisy)))
            values[self._noisy_rows] += self._sigma_column * draws.T
        if self.steps and count:
            steps = self._step_column
            values[self._step_rows] = steps * np.round(values[self._step_rows] / steps)
        return values


def for_scene(
    settings: SensorSettings,
    t0: float,
    grid: SampleGrid,
    control_period: float | None = None,
    t_limit: float = math.inf,
) -> MeasurementChain | None:
    """The chain of a scene's ``sensors`` (None when exact: no work at all is added)."""
    if settings.exact:
        return None
    return MeasurementChain(settings, t0, grid, control_period, t_limit)


class MeasurementChain:
    """Noise, quantization and delay between the plant and what is measured.

    :meth:`advance` advances the plant (taking the delayed states on the way) and returns
    the measured and the exact samples of the grid indices due; :meth:`measurement` is the
    controller's input at the plant's time (a control instant ``t0 + n * control_period``).
    The delay buffers hold only the values taken ahead of their report time (about
    ``delay * (sample_rate + control_rate)`` of them).
    """

    def __init__(
        self,
        settings: SensorSettings,
        t0: float,
        grid: SampleGrid,
        control_period: float | None = None,
        t_limit: float = math.inf,
    ) -> None:
        self.settings = settings
        self.delay = settings.delay
        self.t0, self.t_limit = t0, t_limit
        self.grid = grid
        self.control_period = control_period
        self.sample_errors = ChannelErrors(settings, SAMPLE_STREAM)
        self.measurement_errors = ChannelErrors(settings, MEASUREMENT_STREAM)
        # delayed states taken ahead of their report: samples by grid index, measurements
        self._samples_taken = 0  # grid indices k whose state at t_k - d was taken
        self._sample_rows = np.empty((4, 0))  # their states, from grid index _sample_first
        self._sample_first = 0
        self._controls_taken = 0  # control instants m whose state at t_m - d was taken
        self._measurements: deque[tuple[float, list[float]]] = deque()  # (t_m, state)

    # --- delayed times ---------------------------------------------------------------------
    def control_time(self, m: int) -> float:
        """t_m = t0 + m Tc, the closed-loop contract's expression."""
        assert self.control_period is not None
        return self.t0 + m * self.control_period

    def _samples_due_by(self, t: float) -> int:
        """How many grid indices k have t_k - d <= t."""
        grid, d = self.grid, self.delay
        k = grid.index_after(t + d)
        while k < grid.count and grid.time(k) - d <= t:
            k += 1
        while k > 0 and grid.time(k - 1) - d > t:
            k -= 1
        return k

    def _controls_due_by(self, t: float) -> int:
        """How many control instants m (t_m within the scene) have t_m - d <= t."""
        if self.control_period is None:
            return 0
        d, limit = self.delay, self.t_limit
        m = max(math.floor((t + d - self.t0) / self.control_period) + 1, 0)
        while self.control_time(m) - d <= t and self.control_time(m) <= limit:
            m += 1
        while m > 0 and (self.control_time(m - 1) - d > t or self.control_time(m - 1) > limit):
            m -= 1
        return m

    # --- advancing ---------------------------------------------------------------------------
    def advance(
        self, plant: ImpactPlant, t_end: float, times: np.ndarray
    ) -> tuple[Samples, Samples]:
        """Advance ``plant`` to ``t_end``; (measured, exact) samples at the grid ``times`` due
        in this interval (they must be grid times t_k, in order, none skipped)."""
        if self.delay == 0.0:
            truth = plant.advance_to(t_end, times)
            values = np.array((truth.q1, truth.q1_dot, truth.q2, truth.q2_dot))
        else:
            truth = self._advance_delayed(plant, t_end, times)
            values = self._take_samples(self.grid.index_after(t_end), len(times))
        self.sample_errors.block(values)
        measured = Samples(truth.t, values[0], values[1], values[2], values[3], truth.e)
        return measured, truth

    def _advance_delayed(self, plant: ImpactPlant, t_end: float, times: np.ndarray) -> Samples:
        """Advance with the delayed times of later reports among the sample times."""
        t_start, d = plant.t, self.delay
        while self._measurements and self._measurements[0][0] < t_start:
            self._measurements.popleft()  # not asked for before the plant moved on
        k_from, k_to = self._samples_taken, self._samples_due_by(t_end)
        m_from, m_to = self._controls_taken, self._controls_due_by(t_end)
        self._samples_taken, self._controls_taken = k_to, m_to
        report_times = [self.control_time(m) for m in range(m_from, m_to)]
        delayed_controls = [max(t - d, t_start) for t in report_times]
        n_truth, n_samples = len(times), k_to - k_from
        if not n_truth and not n_samples:  # only measurements (e.g. no output samples)
            taken = plant.advance_to(t_end, delayed_controls)
            states = np.array((taken.q1, taken.q1_dot, taken.q2, taken.q2_dot)).T.tolist()
            self._measurements.extend(zip(report_times, states, strict=True))
            return Samples.empty()
        delayed_samples = np.maximum(self.grid.compute(k_from, k_to) - d, t_start)
        wanted = np.concatenate((times, delayed_samples, delayed_controls))
        order = np.argsort(wanted, kind="stable")
        taken = _advance_sampled(plant, t_end, wanted[order], n_truth)
        rows = np.empty((5, len(wanted)))
        rows[:, order] = (taken.q1, taken.q1_dot, taken.q2, taken.q2_dot, taken.e)
        truth = Samples(np.asarray(times, dtype=np.float64), *rows[:, :n_truth])
        if n_samples:
            block = rows[:4, n_truth : n_truth + n_samples]
            self._sample_rows = np.concatenate((self._sample_rows, block), axis=1)
        controls = rows[:4, n_truth + n_samples :].T.tolist()
        self._measurements.extend(zip(report_times, controls, strict=True))
        return truth

    def _take_samples(self, stop: int, count: int) -> np.ndarray:
        """The delayed states of grid indices [stop - count, stop) (4, count), a new array;
        earlier ones are dropped."""
        first = stop - count
        offset = first - self._sample_first
        assert offset >= 0 and stop <= self._samples_taken, "delayed sample not taken"
        values = self._sample_rows[:, offset : offset + count].copy()
        self._sample_rows = self._sample_rows[:, offset + count :]
        self._sample_first = stop
        return values

    # --- the controller's input --------------------------------------------------------------
    def measurement(self, plant: ImpactPlant) -> PlantState:
        """The measured state at ``plant.t`` (a control instant): the state at t - d with
        noise and quantization (stream :data:`MEASUREMENT_STREAM`)."""
        if self.delay == 0.0:
            state = plant.state
            values = [state.q1, state.q1_dot, state.q2, state.q2_dot]
        else:
            t, pending = plant.t, self._measurements
            while pending and pending[0][0] < t:
                pending.popleft()
            if not pending or pending[0][0] != t:
                raise RuntimeError(
                    f"no delayed measurement was taken for t = {t!r} s: measurements are "
                    "read at the control instants t0 + n * control_period only"
                )
            values = pending.popleft()[1]
        return PlantState(*self.measurement_errors.one(values))
