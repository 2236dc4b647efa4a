# G = 0.9 is below the existence bound (G_min = 0.977 near sigma = -1.5) of the phase resonance
# with two symmetric impacts per period: the PLL reports cannot_lock instead of a false lock.
description: "PLL at G = 0.9, below the 2-IPP existence bound: cannot lock"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: pll, G: 0.9}
pll: {preset: default}
duration: 60.0
output: {sample_rate: 1000.0}
