# The paper's experiment with the PLL gains of Table 2 (Omega_L = 2, Omega_VCO = 0.9901,
# K_p = K_I = 1e-6). With normalized signals these gains leave the loop effectively open at
# Omega_VCO (docs/pll.md): lock takes about a thousand periods, at a lag set by Omega_VCO.
description: "The paper's experiment with the Table 2 PLL gains (loop effectively open)"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: pll, G: 1.1}
pll: {preset: table2, lock_timeout: 200.0, settle_timeout: 250.0}
duration: 300.0
output: {sample_rate: 1000.0}
