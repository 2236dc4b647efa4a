"""The event search's derivative bounds hold, and the increments stay exact across regimes."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vines_msgs_py.params import TABLE1
from vines_rig_sim.flow import LinearFlow


def _flow(M, k, zeta, detune, amplitude, phase, x0, v0):
    c = 2.0 * zeta * math.sqrt(k * M)
    omega = detune * math.sqrt(k / M)
    return LinearFlow(M, c, k, x0, v0, amplitude, phase, omega)


@settings(max_examples=150, deadline=None)
@given(
    M=st.floats(0.5, 5.0),
    k=st.floats(100.0, 20000.0),
    zeta=st.floats(0.001, 0.9),
    detune=st.floats(0.3, 2.0),
    amplitude=st.floats(0.0, 0.01),
    phase=st.floats(0.0, 2.0 * math.pi),
    x0=st.floats(-0.02, 0.02),
    v0=st.floats(-1.0, 1.0),
    s=st.floats(0.0, 3.0),
)
def test_local_bounds_dominate_the_derivatives_on_a_dense_grid(
    M, k, zeta, detune, amplitude, phase, x0, v0, s
):
    """|x''| <= bound2 and |x'''| <= bound3 after s; |x''| <= the beat bound over the span."""
    flow = _flow(M, k, zeta, detune, amplitude, phase, x0, v0)
    *_, bound2, bound3, span_bound2 = flow.local(s)
    assert span_bound2 <= bound2
    periods = 2.0 * math.pi / flow.forcing.omega_n
    h = np.linspace(0.0, 3.0 * periods, 3001)
    exp_lam, exp_mu = np.exp(flow.lam * (s + h)), np.exp(flow.mu * (s + h))
    x2 = (flow.Z * flow.lam**2 * exp_lam + flow.P * flow.mu**2 * exp_mu).real
    x3 = (flow.Z * flow.lam**3 * exp_lam + flow.P * flow.mu**3 * exp_mu).real
    slack, underflow = 1.0 + 1e-12, 1e-300  # relative rounding; subnormal results lose digits
    assert np.max(np.abs(x2)) <= bound2 * slack + underflow
    assert np.max(np.abs(x3)) <= bound3 * slack + underflow
    within_span = h <= flow.forcing.span
    assert np.max(np.abs(x2[within_span])) <= span_bound2 * slack + underflow


def test_beat_bound_is_tighter_near_resonance():
    """Forced near resonance (case (b) of the benchmarks) the two phasors turn together."""
    rig = TABLE1
    flow = LinearFlow(rig.M, rig.c, rig.k, 0.0, 0.0, rig.E_from_G(1.1), 0.0, 0.99 * rig.omega0)
    *_, bound2, _, span_bound2 = flow.local(0.3)
    assert span_bound2 < 0.75 * bound2


@pytest.mark.parametrize("z_size", [0.05, 0.999, 1.0, 1.001])
def test_increments_are_exact_at_the_regime_boundaries(z_size):
    """x(s) - x0 - v0 s and x'(s) - v0 against 40 digits where the evaluation switches form."""
    mpmath = pytest.importorskip("mpmath")
    rig = TABLE1
    flow = LinearFlow(rig.M, rig.c, rig.k, 0.012, -0.4, 1.4e-4, 0.7, 0.99 * rig.omega0)
    s = z_size / flow.forcing.omega_n
    curvature, velocity_increment, *_ = flow.local(s)
    with mpmath.workdps(40):
        Z, P, lam, mu = (mpmath.mpc(v) for v in (flow.Z, flow.P, flow.lam, flow.mu))
        x0, v0 = (Z + P).real, (Z * lam + P * mu).real
        exp_lam, exp_mu = mpmath.exp(lam * s), mpmath.exp(mu * s)
        exact_curvature = (Z * exp_lam + P * exp_mu).real - x0 - v0 * s
        exact_velocity = (Z * lam * exp_lam + P * mu * exp_mu).real - v0
    scale = flow.derivative_bound(2, 0.0)  # the increments' natural sizes: scale s^2/2, scale s
    assert abs(curvature - float(exact_curvature)) <= 1e-14 * scale * s * s
    assert abs(velocity_increment - float(exact_velocity)) <= 1e-14 * scale * s
