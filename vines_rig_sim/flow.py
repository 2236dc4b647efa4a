"""Closed-form flow of the base-excited linear oscillator between events (Eq. 1).

    mass x'' + c x' + k x = k e + c e',   e(s) = E sin(phi + omega s),   x(0) = x0, x'(0) = v0

in local time s since the flight's origin. With lam = -alpha + i omega_d (the underdamped
eigenvalue) and mu = i omega,

    x(s) = Re[Z exp(lam s) + P exp(mu s)],

P is the harmonic particular solution and Z fits the initial conditions. Increments
x(s) - x0 - v0 s and x'(s) - v0 are formed with phi1(z) = e^z - 1 and phi2(z) = e^z - 1 - z so
that they stay accurate to rounding relative to their own size when s is tiny (very short
flights near a Zeno accumulation). Free flight uses mass = M; sticking uses mass = M + m.
"""

from __future__ import annotations

import cmath
import math

from vines_rig_sim.events import PlantError

_PHI2_SERIES_RADIUS = 0.05
"""Below this |z|, exp(z) - 1 - z by its Taylor series to z^9 (remainder < 1e-17 relative)."""
_PHI2_SERIES = tuple(1.0 / math.factorial(n) for n in range(9, 1, -1))


def expm1_complex(z: complex) -> complex:
    """exp(z) - 1 without cancellation for small |z|."""
    em1 = math.expm1(z.real)
    half_sin = math.sin(0.5 * z.imag)
    real = em1 * math.cos(z.imag) - 2.0 * half_sin * half_sin
    return complex(real, (em1 + 1.0) * math.sin(z.imag))


def phi2_with_scale(z: complex, expm1_z: complex) -> tuple[complex, float]:
    """(exp(z) - 1 - z, size of the rounding error's scale) given expm1_z = exp(z) - 1.

    The series needs no subtraction; above the radius the subtraction loses at most
    log10(2 / 0.05) ~ 1.6 digits, which the returned scale |expm1_z| + |z| accounts for.
    """
    if abs(z) > _PHI2_SERIES_RADIUS:
        return expm1_z - z, abs(expm1_z) + abs(z)
    value = 0j
    for coefficient in _PHI2_SERIES:  # Horner, z^9/9! + ... + z^2/2!
        value = value * z + coefficient
    value *= z * z
    return value, abs(value)


def check_underdamped(mass: float, c: float, k: float) -> None:
    """The flow below needs complex eigenvalues: c < 2 sqrt(k mass)."""
    c_critical = 2.0 * math.sqrt(k * mass)
    if c >= c_critical:
        raise PlantError(
            f"c = {c} N s/m is at or above critical damping 2 sqrt(k M) = {c_critical:.6g} N s/m; "
            "the plant supports underdamped rigs only (0 <= c < 2 sqrt(k M))"
        )


def check_drive(mass: float, c: float, k: float, omega: float) -> complex:
    """k - mass omega^2 + i c omega (the harmonic response's denominator); no c = 0 resonance."""
    denominator = complex(k - mass * omega * omega, c * omega)
    if abs(denominator) <= 1e-12 * k:
        raise PlantError(
            f"undamped oscillator (c = 0) driven at its natural frequency omega = {omega} "
            "rad/s: the response grows without bound; add damping or detune"
        )
    return denominator


class LinearFlow:
    """The oscillator's exact solution from (x0, v0) under one harmonic segment of e."""

    __slots__ = (
        "P",
        "P_mu",
        "P_mu2",
        "Z",
        "Z_lam",
        "Z_lam2",
        "abs_P",
        "abs_Z",
        "alpha",
        "bound_P2",
        "bound_P3",
        "bound_Z2",
        "bound_Z3",
        "e_hat",
        "lam",
        "mu",
        "omega",
        "omega_n",
        "v0",
        "x0",
    )

    def __init__(
        self,
        mass: float,
        c: float,
        k: float,
        x0: float,
        v0: float,
        amplitude: float,
        phase: float,
        omega: float,
    ) -> None:
        check_underdamped(mass, c, k)
        self.x0, self.v0 = x0, v0
        self.alpha = c / (2.0 * mass)
        self.omega_n = math.sqrt(k / mass)
        omega_d = math.sqrt(k / mass - self.alpha * self.alpha)
        self.lam = complex(-self.alpha, omega_d)
        self.mu = complex(0.0, omega)
        self.omega = omega
        # e(s) = Re[e_hat exp(mu s)] with e_hat = -i E exp(i phi)
        self.e_hat = complex(amplitude * math.sin(phase), -amplitude * math.cos(phase))
        if amplitude == 0.0:
            self.P = 0j
        else:
            denominator = check_drive(mass, c, k, omega)
            self.P = complex(k, c * omega) * self.e_hat / denominator
        re_z = x0 - self.P.real
        im_z = -(v0 - (self.P * self.mu).real + self.alpha * re_z) / omega_d
        self.Z = complex(re_z, im_z)
        self.abs_Z, self.abs_P = abs(self.Z), abs(self.P)
        self.Z_lam, self.Z_lam2 = self.Z * self.lam, self.Z * self.lam**2
        self.P_mu, self.P_mu2 = self.P * self.mu, self.P * self.mu**2
        self.bound_Z2, self.bound_Z3 = self.abs_Z * self.omega_n**2, self.abs_Z * self.omega_n**3
        self.bound_P2, self.bound_P3 = self.abs_P * omega**2, self.abs_P * omega**3

    # --- scalar evaluation (event loop) ---
    def local(self, s: float) -> tuple[float, float, float, float, float, float]:
        """Everything the event search needs at s, from two complex exponentials.

        Returns (x(s) - x0 - v0 s, x'(s) - v0, x''(s), rounding scale of the first, bound on
        |x''| over [s, inf), bound on |x'''| over [s, inf)). The increments are accurate
        relative to their own size even for tiny s.
        """
        lam_s = self.lam * s
        em1_lam = expm1_complex(lam_s)
        phi2_lam, scale_lam = phi2_with_scale(lam_s, em1_lam)
        exp_lam = em1_lam + 1.0
        decay = abs(exp_lam)  # e^(-alpha s)
        curvature = self.Z * phi2_lam
        velocity = self.Z_lam * em1_lam
        acceleration = self.Z_lam2 * exp_lam
        scale = self.abs_Z * scale_lam
        if self.abs_P:
            mu_s = self.mu * s
            em1_mu = expm1_complex(mu_s)
            phi2_mu, scale_mu = phi2_with_scale(mu_s, em1_mu)
            curvature += self.P * phi2_mu
            velocity += self.P_mu * em1_mu
            acceleration += self.P_mu2 * (em1_mu + 1.0)
            scale += self.abs_P * scale_mu
        bound2 = self.bound_Z2 * decay + self.bound_P2
        bound3 = self.bound_Z3 * decay + self.bound_P3
        return curvature.real, velocity.real, acceleration.real, scale, bound2, bound3

    def derivative(self, order: int, s: float) -> float:
        """d^order x / ds^order at s (order >= 1)."""
        if s == 0.0:
            return (self.Z * self.lam**order + self.P * self.mu**order).real
        return (
            self.Z * self.lam**order * cmath.exp(self.lam * s)
            + self.P * self.mu**order * cmath.exp(self.mu * s)
        ).real

    def derivative_bound(self, order: int, s: float) -> float:
        """Rigorous bound on |d^n x / ds^n| over [s, inf): |Z| wn^n e^(-alpha s) + |P| w^n."""
        return (
            self.abs_Z * self.omega_n**order * math.exp(-self.alpha * s)
            + self.abs_P * self.omega**order
        )

    def displacement_bound(self) -> float:
        """Rigorous bound on |x(s)| for all s >= 0."""
        return self.abs_Z + self.abs_P
