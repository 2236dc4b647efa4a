"""The rig parameter model shared by every vines package.

Physical parameters (SI, Eqs. 1-2): primary mass ``M`` [kg], damping ``c`` [N s/m],
stiffness ``k`` [N/m], particle mass ``m`` [kg], half cavity width ``b`` [m] and Newton's
coefficient of restitution ``r`` [-]. The paper's Table 1 is the default.

Normalized set (Eqs. 3-6, 40): eps = m/M, omega0 = sqrt(k/M), lambda = c/(m omega0),
R = (1-r)/(1+r); G = E/(eps b), Omega = omega/omega0, tau = omega0 t, and the barycentric
coordinates v = (q1 + eps q2)/b, w = (q1 - q2)/b with primes d/dtau.

Ranges (:data:`RANGES`): each parameter spans rigs from a milligram MEMS resonator to a
10 000 t structure, and no further, so that every derived quantity stays finite in float64,
far from overflow and (for the rig's own scales) underflow: omega0 = sqrt(k/M) lies in
[1e-5, 1e9] rad/s, eps = m/M in [1e-13, 1e13], lambda = c/(m omega0) below 1e21, b omega0 in
[1e-14, 1e12] m/s; the highest powers the closed forms and the plant's event search form
(lambda^4, cubes of b omega0 and of the drive's speed E omega0 <= 1e31 m/s) stay below 1e100
and, for the rig scales, above 1e-100. ``c`` reaches the critical damping 2 sqrt(k M) <=
6.3e9 N s/m of every rig in range; ``b`` goes from a nanometre (a smaller cavity is below the
roughness of its walls; scenes also check b against the plant's resolution of the motion,
``vines_experiment.scene``) to a kilometre. The normalized forcing level is bounded by
:data:`G_MAX`, the detuning by :data:`SIGMA_MAX`, the drive frequency by :data:`OMEGA_MAX`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

from vines_msgs_py.checks import bounded_number, finite_number
from vines_msgs_py.errors import VinesError
from vines_msgs_py.settings import from_mapping, setting

if TYPE_CHECKING:  # the conversions take arrays too; numpy is not needed to build a rig
    import numpy as np

EPSILON_SMALL_LIMIT = 0.1
"""Above this mass ratio the first-order multiple scales analysis is not reliable."""

RANGES: dict[str, tuple[float, float]] = {
    "M": (1e-6, 1e7),
    "c": (0.0, 1e10),
    "k": (1e-3, 1e12),
    "m": (1e-6, 1e7),
    "b": (1e-9, 1e3),
    "r": (0.0, 1.0),
}
"""Allowed [min, max] of each physical parameter, SI (module docstring: why)."""
UNITS = {"M": "kg", "c": "N s/m", "k": "N/m", "m": "kg", "b": "m", "r": ""}

G_MAX = 1e6
"""Largest normalized forcing level G = E/(eps b). The NES acts from G_min of (55), O(1) for
any rig, up; 1e6 times that keeps G^2 in the resonance quartic (64) and the drive amplitude
E = eps G b (at most 1e22 m over the rig ranges) finite with room to spare."""
SIGMA_MAX = 1e6
"""Largest |sigma| of the detuning Omega = 1 + sigma eps (24): the slow flow is an expansion
for sigma = O(1); 1e6 keeps sigma^2 in (54) and (55) finite for every rig in range."""
OMEGA_MAX = 1e3
"""Largest normalized drive frequency omega/omega0: far above resonance (the LO's response to
the base falls as 1/Omega), and the drive period stays resolved by float64 times."""


class ParameterError(VinesError, ValueError):
    """A rig parameter is outside its allowed range (the message names it and the range)."""


class ParameterWarning(UserWarning):
    """The parameters are valid but outside the range where the paper's analysis holds."""


def _check_finite(name: str, value: Any) -> float:
    return finite_number(name, value, ParameterError)


def _check_positive(name: str, value: Any, unit: str) -> float:
    return bounded_number(name, value, ParameterError, exclusive=True, unit=unit)


def _check_range(name: str, value: Any) -> float:
    low, high = RANGES[name]
    return bounded_number(name, value, ParameterError, low, maximum=high, unit=UNITS[name])


@dataclass(frozen=True)
class RigParameters:
    """Physical LO-VI NES parameters in SI units; validated on construction."""

    M: float = setting(3.807, "Primary (LO) mass, 1e-6 to 1e7.", "kg")
    c: float = setting(2.53, "Primary damping, 0 to 1e10.", "N s/m")
    k: float = setting(11.68e3, "Primary stiffness, 1e-3 to 1e12.", "N/m")
    m: float = setting(0.032, "Particle (NES) mass, 1e-6 to 1e7.", "kg")
    b: float = setting(
        0.015, "Half the cavity width: contact at |q1 - q2| = b (2), 1e-9 to 1e3.", "m"
    )
    r: float = setting(0.65, "Newton's coefficient of restitution (2), 0 to 1.")

    def __post_init__(self) -> None:
        for name in RANGES:
            object.__setattr__(self, name, _check_range(name, getattr(self, name)))

    # --- normalized parameters, Eqs. (3) and (40) ---
    @property
    def epsilon(self) -> float:
        """Mass ratio eps = m/M (3)."""
        return self.m / self.M

    @property
    def omega0(self) -> float:
        """Undamped natural frequency of the LO, omega0 = sqrt(k/M) [rad/s] (3)."""
        return math.sqrt(self.k / self.M)

    @property
    def lam(self) -> float:
        """Normalized damping lambda = c/(m omega0) (3)."""
        return self.c / (self.m * self.omega0)

    @property
    def R(self) -> float:
        """Restitution parameter R = (1-r)/(1+r) (40)."""
        return (1.0 - self.r) / (1.0 + self.r)

    def analysis_warnings(self) -> list[str]:
        """Reasons why the paper's first-order 2-IPP analysis may not hold for this rig."""
        notes = []
        if self.epsilon > EPSILON_SMALL_LIMIT:
            notes.append(
                f"mass ratio eps = {self.epsilon:.3g} is not small (> {EPSILON_SMALL_LIMIT}): "
                "the first-order multiple scales analysis loses accuracy"
            )
        if self.r == 0.0:
            notes.append(
                "r = 0 is a plastic impact (R = 1): the particle sticks to the wall and the "
                "2-impacts-per-period analysis does not apply"
            )
        return notes

    def warn_if_outside_analysis(self) -> None:
        for note in self.analysis_warnings():
            warnings.warn(note, ParameterWarning, stacklevel=2)

    # --- conversions physical <-> normalized, Eqs. (3)-(6) ---
    def G_from_E(self, E: float | np.ndarray) -> float | np.ndarray:
        """Normalized forcing level G = E/(eps b) from the base amplitude E [m] (3)."""
        return E / (self.epsilon * self.b)

    def E_from_G(self, G: float | np.ndarray) -> float | np.ndarray:
        """Base displacement amplitude E = eps G b [m] (3)."""
        return self.epsilon * G * self.b

    def Omega_from_omega(self, omega: float | np.ndarray) -> float | np.ndarray:
        return omega / self.omega0

    def omega_from_Omega(self, Omega: float | np.ndarray) -> float | np.ndarray:
        return Omega * self.omega0

    def sigma_from_Omega(self, Omega: float | np.ndarray) -> float | np.ndarray:
        """Detuning sigma from Omega = 1 + sigma eps (24)."""
        return (Omega - 1.0) / self.epsilon

    def Omega_from_sigma(self, sigma: float | np.ndarray) -> float | np.ndarray:
        return 1.0 + sigma * self.epsilon

    def tau_from_t(self, t: float | np.ndarray) -> float | np.ndarray:
        """Dimensionless time tau = omega0 t (5)."""
        return self.omega0 * t

    def t_from_tau(self, tau: float | np.ndarray) -> float | np.ndarray:
        return tau / self.omega0

    def to_normalized_state(self, q1, q1_dot, q2, q2_dot):
        """(q1, q1', q2, q2') in SI -> (v, w, v', w') of Eqs. (4)-(6), primes d/dtau."""
        eps, b, w0 = self.epsilon, self.b, self.omega0
        v = (q1 + eps * q2) / b
        w = (q1 - q2) / b
        v_prime = (q1_dot + eps * q2_dot) / (b * w0)
        w_prime = (q1_dot - q2_dot) / (b * w0)
        return v, w, v_prime, w_prime

    def from_normalized_state(self, v, w, v_prime, w_prime):
        """(v, w, v', w') -> (q1, q1', q2, q2') in SI; inverse of :meth:`to_normalized_state`."""
        eps, b, w0 = self.epsilon, self.b, self.omega0
        q1 = b * (v + eps * w) / (1.0 + eps)
        q2 = b * (v - w) / (1.0 + eps)
        q1_dot = b * w0 * (v_prime + eps * w_prime) / (1.0 + eps)
        q2_dot = b * w0 * (v_prime - w_prime) / (1.0 + eps)
        return q1, q1_dot, q2, q2_dot

    @classmethod
    def from_normalized(
        cls, *, epsilon: float, lam: float, omega0: float, R: float, M: float, b: float
    ) -> RigParameters:
        """Physical parameters from (eps, lambda, omega0, R) and the scales M [kg], b [m]."""
        epsilon = _check_positive("epsilon", epsilon, "")
        omega0 = _check_positive("omega0", omega0, "rad/s")
        lam = _check_finite("lambda", lam)
        if lam < 0.0:
            raise ParameterError(f"lambda must be >= 0, got {lam}")
        R = _check_finite("R", R)
        if not 0.0 <= R <= 1.0:
            raise ParameterError(f"R must lie in [0, 1] (r in [0, 1]), got {R}")
        M = _check_positive("M", M, "kg")
        m = epsilon * M
        return cls(M=M, c=lam * m * omega0, k=M * omega0**2, m=m, b=b, r=(1.0 - R) / (1.0 + R))

    def normalized(self) -> dict[str, float]:
        return {"epsilon": self.epsilon, "lambda": self.lam, "omega0": self.omega0, "R": self.R}

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_mapping(cls, values: dict[str, Any], *, where: str = "rig") -> RigParameters:
        """Build from a mapping of physical parameter names; unknown names are an error."""
        return from_mapping(cls, values, f"{where} parameter", ParameterError)


TABLE1 = RigParameters()
"""The paper's Table 1 rig."""

FIG9_NORMALIZED_STATE = (1.3501, -0.6667, 0.0602, 0.0602)
"""(v0, w0, v0', w0') of Fig. 9: the initial state of the paper's experiment (Table 2)."""
