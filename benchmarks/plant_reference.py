"""Extended-precision reference for the plant benchmarks: the same model in mpmath.

An independent re-implementation of Eqs. (1)-(2) with one harmonic forcing e = E sin(Theta +
omega t): closed-form LO flow (mpmath complex exponentials), particle linear, impacts located by
a fine scan of both gaps (plus a check of every local minimum between scan points, so grazing
contacts are not missed) and refined by bisection to the working precision, Newton's law with
momentum conservation. No sticking (the benchmark cases have none after t = 0). Verified by
agreeing with itself at two precisions (see :func:`precision_gap`).
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath as mp

from vines_msgs_py.params import RigParameters


@dataclass
class Reference:
    impact_times: list  # mpf
    impact_walls: list[int]
    sample_times: list[float]
    q1: list  # mpf at sample_times


def _flight(rig, E, theta, omega, t0, q1, v1):
    """Closed-form x(t) of M x'' + c x' + k x = k e + c e' from (q1, v1) at t0 (mpmath)."""
    M, c, k = mp.mpf(rig.M), mp.mpf(rig.c), mp.mpf(rig.k)
    alpha = c / (2 * M)
    lam = mp.mpc(-alpha, mp.sqrt(k / M - alpha**2))
    mu = mp.mpc(0, omega)
    phi = theta + omega * t0
    e_hat = -1j * E * mp.expj(phi)
    P = (k + c * mu) * e_hat / (k + c * mu + M * mu**2) if E != 0 else mp.mpc(0)
    re_z = q1 - P.real
    im_z = -(v1 - (P * mu).real + alpha * re_z) / lam.imag
    Z = mp.mpc(re_z, im_z)

    def x(t):
        s = t - t0
        return (Z * mp.exp(lam * s) + P * mp.exp(mu * s)).real

    def v(t):
        s = t - t0
        return (Z * lam * mp.exp(lam * s) + P * mu * mp.exp(mu * s)).real

    return x, v


def _bisect(f, a, b, tol):
    fa = f(a)
    while b - a > tol:
        mid = (a + b) / 2
        fm = f(mid)
        if (fm > 0) == (fa > 0):
            a, fa = mid, fm
        else:
            b = mid
    return (a + b) / 2


def simulate(
    rig: RigParameters,
    state: tuple[float, float, float, float],
    E: float,
    theta: float,
    omega: float,
    duration: float,
    sample_times: list[float],
    dps: int = 40,
    scan_step: float = 2e-4,
) -> Reference:
    """Impact times and sampled q1 over [0, duration] at ``dps`` decimal digits."""
    with mp.workdps(dps):
        b, r = mp.mpf(rig.b), mp.mpf(rig.r)
        M, m = mp.mpf(rig.M), mp.mpf(rig.m)
        E, theta, omega = mp.mpf(E), mp.mpf(theta), mp.mpf(omega)
        q1, v1, q2, v2 = (mp.mpf(x) for x in state)
        t0, t_end = mp.mpf(0), mp.mpf(duration)
        tol = mp.mpf(10) ** (-(dps - 6))
        impacts, walls = [], []
        samples = sorted(sample_times)
        out = []
        departing = 0  # wall the particle starts on (gap 0), checked only once it has opened
        if abs(abs(q1 - q2) - b) < mp.mpf(10) ** (-12) * b:
            departing = 1 if q1 - q2 > 0 else -1
        while True:
            x, xd = _flight(rig, E, theta, omega, t0, q1, v1)
            q2_0, t_start = q2, t0

            def gap(t, wall, x=x, q2_0=q2_0, v2=v2, t_start=t_start):
                return b - wall * (x(t) - q2_0 - v2 * (t - t_start))

            def gap_rate(t, wall, xd=xd, v2=v2):
                return -wall * (xd(t) - v2)

            hit = None
            a = t0
            while hit is None and a < t_end:
                z = min(a + scan_step, t_end)
                for wall in (1, -1):
                    if wall == departing and a == t0:
                        continue  # starts at 0 and opens
                    if gap(z, wall) <= 0:
                        hit = (_bisect(lambda t, w=wall: gap(t, w), a, z, tol), wall)
                        break
                    if gap_rate(a, wall) < 0 < gap_rate(z, wall):  # a local minimum inside
                        t_min = _bisect(lambda t, w=wall: gap_rate(t, w), a, z, tol)
                        if gap(t_min, wall) <= 0:
                            hit = (_bisect(lambda t, w=wall: gap(t, w), a, t_min, tol), wall)
                            break
                a = z
            t_hit = hit[0] if hit else t_end
            while samples and samples[0] <= t_hit:
                out.append(x(mp.mpf(samples.pop(0))))
            if hit is None:
                return Reference(impacts, walls, list(sample_times), out)
            t_hit, wall = hit
            q1, v1 = x(t_hit), xd(t_hit)
            q2 = q1 - wall * b
            before = v1 - v2
            v1 = v1 - m * (1 + r) * before / (M + m)
            v2 = v1 + r * before
            impacts.append(t_hit)
            walls.append(wall)
            t0, departing = t_hit, wall


def precision_gap(low: Reference, high: Reference) -> tuple[float, float]:
    """Max difference of impact times and sampled q1 between two precisions."""
    if len(low.impact_times) != len(high.impact_times):
        raise RuntimeError("the reference changes its impact count with precision")
    pairs = zip(low.impact_times, high.impact_times, strict=True)
    dt = max((abs(a - b) for a, b in pairs), default=mp.mpf(0))
    dq = max(abs(a - b) for a, b in zip(low.q1, high.q1, strict=True))
    return float(dt), float(dq)
