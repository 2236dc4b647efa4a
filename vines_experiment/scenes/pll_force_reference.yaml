# The paper's experiment with the phase referred to the force k e + c e' on the primary mass
# (the phase-resonance condition of the underlying nonlinear mode) instead of the base
# displacement e of (82): the lock point moves by atan(eps lambda Omega) = 0.69 deg.
description: "The paper's experiment with the phase referred to the force k e + c e'"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: pll, G: 1.1}
pll: {preset: default, phase_reference: force}
duration: 120.0
output: {sample_rate: 1000.0}
