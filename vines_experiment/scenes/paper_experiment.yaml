# The paper's experiment (Sec. 5.3, Figs. 9-12): Table 1 rig, G = 1.1 from the Fig. 9 initial
# conditions, PLL to phase resonance (lag pi/2 of v behind e), release at a zero crossing of e,
# then free decay until the NES is inactive. From rest the LO never reaches the cavity wall at
# G = 1.1, so the 2-impacts-per-period regime is reached only from these initial conditions.
description: "The paper's experiment: Table 1, G = 1.1 from the Fig. 9 state, PLL, release, free decay"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: pll, G: 1.1}
pll: {preset: default}
duration: 120.0
output: {sample_rate: 1000.0}
