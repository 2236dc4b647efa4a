description: "G = 1.1 fixed-frequency forcing at Omega = 0.9901 (Table 2's VCO frequency), particle at rest against a wall, 20 s"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial: {q1: 0.0, q1_dot: 0.0, q2: 0.015, q2_dot: 0.0}   # q1 - q2 = -b: on the wall
excitation: {mode: fixed, G: 1.1, Omega: 0.9901, phase: 0.0}
duration: 20.0
output: {sample_rate: 1000.0}
