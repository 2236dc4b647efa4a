"""Discrete-time blocks of the phase-locked loop of Sec. 5.1 (Fig. 6), pure Python.

Time inside the blocks is the paper's dimensionless ``tau = omega0 t``; ``dtau`` is one control
period. Every block holds its own state and is advanced once per control step.

- :class:`PhasorDetector`: response phasor of the fundamental of the reference signal, averaged
  over exactly one VCO period (the gain-independent lock point, see docs/pll.md);
- :func:`product_detector`: the paper's e_error = e~ v (83), with the sign of ERRATA 10;
- :class:`LowPassFilter`: (85)-(86), exact zero-order-hold discretization;
- :class:`PIController`: (87) in the corrected form y = K_p e + K_I int e (ERRATA 11);
- :class:`VoltageControlledOscillator`: (89)-(90), phase integration of Omega_VCO + y;
- :class:`LockDetector`, :class:`SettleDetector`, :class:`ModulationDetector`: per-period
  criteria for "locked", "settled" and "cannot lock".
"""

from __future__ import annotations

import cmath
import itertools
import math
from collections import deque

TWO_PI = 2.0 * math.pi


def wrap_phase(angle: float) -> float:
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def product_detector(reference: float, v: float) -> float:
    """Phase detector (83): e_error = e~ v.

    For e~ = eps G sin(Theta) and v = C sin(Theta - pi/2 - phi) its mean is
    (1/2) eps G C cos(phi + pi/2) = -(1/2) eps G C sin(phi) (ERRATA 10), plus a 2 Omega ripple
    of the same size.
    """
    return reference * v


class PhasorDetector:
    """Phasor of the fundamental of v relative to the VCO, averaged over one VCO period.

    Each sample gives the phasor z of the sinusoid at the VCO phase through the last two
    displacement samples: v_n = Im(z e^{i Theta_n}), v_{n-1} = Im(z e^{i Theta_{n-1}}), i.e.
    z = (v_n e^{-i Theta_{n-1}} - v_{n-1} e^{-i Theta_n}) / sin(Theta_n - Theta_{n-1}). For
    v = C sin(Theta + alpha) this is exactly C e^{i alpha}; a harmonic k of v adds terms at
    (k - 1) Omega and -(k + 1) Omega, which have zero mean over one period. So the average of
    the piecewise-linear interpolant of z over the last VCO period 2 pi/Omega is the
    fundamental's phasor without ripple: its argument alpha is the phase of v relative to the
    excitation (lag = -alpha), its modulus the amplitude C of the fundamental. Only
    displacements are used, because the velocity of q1 jumps at every impact; the first sample
    uses z = (v'/Omega + i v) e^{-i Theta}. Before one period has elapsed the average runs over
    the available history.
    """

    def __init__(self) -> None:
        self._history: deque[tuple[float, complex, complex]] = deque()  # (tau, z, int z)
        self._previous: tuple[float, float] | None = None  # (v, Theta) of the last sample
        self.instantaneous = 0j
        self.phasor = 0j

    def _sample_phasor(self, v: float, v_prime: float, theta: float, Omega: float) -> complex:
        previous = self._previous
        self._previous = (v, theta)
        if previous is None:
            return complex(v_prime / Omega, v) * cmath.exp(complex(0.0, -theta))
        v_last, theta_last = previous
        determinant = math.sin(theta - theta_last)
        x = (v * math.cos(theta_last) - v_last * math.cos(theta)) / determinant
        y = (v_last * math.sin(theta) - v * math.sin(theta_last)) / determinant
        return complex(x, y)

    def update(self, tau: float, v: float, v_prime: float, theta: float, Omega: float) -> complex:
        """Add the sample at ``tau``; return the phasor averaged over one period 2 pi/Omega."""
        z = self._sample_phasor(v, v_prime, theta, Omega)
        history = self._history
        if history:
            tau_last, z_last, integral_last = history[-1]
            integral = integral_last + 0.5 * (tau - tau_last) * (z + z_last)
        else:
            integral = 0j
        history.append((tau, z, integral))
        window_start = tau - TWO_PI / Omega
        while len(history) > 2 and history[1][0] <= window_start:
            history.popleft()
        tau_a, z_a, integral_a = history[0]
        if tau_a >= window_start or len(history) == 1:
            span = tau - tau_a
            self.phasor = z if span <= 0.0 else (integral - integral_a) / span
        else:  # the window starts inside the first interval: integrate its linear interpolant
            tau_b, z_b, _ = history[1]
            h = tau_b - tau_a
            s = window_start - tau_a
            integral_start = integral_a + s * z_a + 0.5 * s * s * (z_b - z_a) / h
            self.phasor = (integral - integral_start) / (tau - window_start)
        self.instantaneous = z
        return self.phasor


class LowPassFilter:
    """First-order low-pass (85)-(86), G_LPF(s) = Omega_L/(s + Omega_L), in tau.

    Exact zero-order-hold discretization: with the input held over one control period,
    x_{n+1} = a x_n + (1 - a) u_n, a = exp(-Omega_L dtau). :attr:`output` is x_n, which depends
    only on the inputs before step n (strictly causal).
    """

    def __init__(self, Omega_L: float, dtau: float, initial: float = 0.0) -> None:
        self.decay = math.exp(-Omega_L * dtau)
        self.output = initial

    def update(self, u: float) -> float:
        """Advance one control period with input ``u`` held; return the new output."""
        self.output = self.decay * self.output + (1.0 - self.decay) * u
        return self.output


class PIController:
    """PI controller (87), y = K_p e + K_I int_0^tau e dtau (ERRATA 11).

    The integral of the held input is exact (the ZOH discretization of 1/s): the output at step
    n uses the integral over the steps before n.
    """

    def __init__(self, K_p: float, K_I: float, dtau: float) -> None:
        self.K_p = K_p
        self.K_I = K_I
        self.dtau = dtau
        self.integral = 0.0

    def update(self, e: float) -> float:
        """Output for input ``e`` at this step; then integrate ``e`` over the control period."""
        y = self.K_p * e + self.K_I * self.integral
        self.integral += e * self.dtau
        return y


class VoltageControlledOscillator:
    """VCO (89)-(90): Theta = int (Omega_VCO + y) dtau, excitation e~ = eps G sin(Theta).

    Physical form used by the plant: frequency omega = (Omega_VCO + y) omega0 [rad/s] held over
    a control interval, so Theta(t_{n+1}) = Theta(t_n) + omega (t_{n+1} - t_n), the very
    expression the plant evaluates for the segment: the phase is continuous.
    """

    def __init__(self, Omega_VCO: float, omega0: float, theta0: float = 0.0) -> None:
        self.Omega_VCO = Omega_VCO
        self.omega0 = omega0
        self.theta = theta0
        self.Omega = Omega_VCO

    @property
    def omega(self) -> float:
        """Current frequency [rad/s]."""
        return self.Omega * self.omega0

    def set_control(self, y: float) -> None:
        """Frequency correction y from the PI controller, held until the next step."""
        self.Omega = self.Omega_VCO + y

    def advance(self, dt: float) -> float:
        """Integrate the phase over ``dt`` seconds at the held frequency; return Theta."""
        self.theta = self.theta + self.omega * dt
        return self.theta


class LockDetector:
    """|phase error| < tolerance for ``periods`` consecutive VCO periods (NLtest criterion).

    Any sample outside the band resets the count; a period counts when all its samples were
    inside the band.
    """

    def __init__(self, tolerance: float, periods: int) -> None:
        self.tolerance = tolerance
        self.periods = periods
        self.count = 0
        self._period_clean = True

    @property
    def locked(self) -> bool:
        return self.count >= self.periods

    def update(self, phase_error: float, period_completed: bool) -> bool:
        """Account for one sample; ``period_completed``: a VCO period ended at this sample."""
        if abs(phase_error) >= self.tolerance:
            self.count = 0
            self._period_clean = False
        if period_completed:
            if self._period_clean:
                self.count += 1
            self._period_clean = True
        return self.locked


class SettleDetector:
    """Amplitude constant: (max - min)/mean <= tolerance over the last ``periods`` periods."""

    def __init__(self, tolerance: float, periods: int) -> None:
        self.tolerance = tolerance
        self._amplitudes: deque[float] = deque(maxlen=periods + 1)

    def reset(self) -> None:
        self._amplitudes.clear()

    @property
    def spread(self) -> float:
        """Relative spread of the amplitude over the window (inf until the window is full)."""
        values = self._amplitudes
        assert values.maxlen is not None  # set in __init__
        if len(values) < values.maxlen:
            return math.inf
        return (max(values) - min(values)) * len(values) / sum(values)

    def update(self, amplitude: float) -> bool:
        """Add the amplitude at the end of a VCO period; True when settled."""
        self._amplitudes.append(amplitude)
        return self.spread <= self.tolerance


class ModulationDetector:
    """A response amplitude that goes up and down by more than ``tolerance`` over a window.

    Over the last ``periods`` period amplitudes C_k, the back-and-forth motion
    (sum |C_{k+1} - C_k| - |C_last - C_first|)/(2 mean C) is zero for a monotonic relaxation
    (the approach to a steady state) and of the order of the modulation depth for a strongly
    modulated or irregular response.
    """

    def __init__(self, tolerance: float, periods: int) -> None:
        self.tolerance = tolerance
        self._amplitudes: deque[float] = deque(maxlen=periods + 1)

    @property
    def index(self) -> float:
        values = self._amplitudes
        assert values.maxlen is not None  # set in __init__
        if len(values) < values.maxlen:
            return 0.0
        items = list(values)
        variation = sum(abs(b - a) for a, b in itertools.pairwise(items))
        net = abs(items[-1] - items[0])
        return (variation - net) * len(items) / (2.0 * sum(items))

    def update(self, amplitude: float) -> bool:
        """Add the amplitude at the end of a VCO period; True when the response modulates."""
        self._amplitudes.append(amplitude)
        return self.index > self.tolerance
