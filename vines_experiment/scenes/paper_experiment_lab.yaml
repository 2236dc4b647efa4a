# The paper's experiment (paper_experiment.yaml: Table 1, G = 1.1 from the Fig. 9 state, PLL,
# release at a zero crossing of e, free decay) measured through a laboratory measurement
# chain: laser displacement sensors with um noise and resolution and 0.5 ms latency
# (sensors preset lab, docs/sensors.md). The samples (samples.csv, /vines/plant/samples) are
# the measured values; the exact state is in ground_truth.csv and /vines/plant/true_samples.
# The PLL compensates the chain's delay and sizes its thresholds from the noise (docs/pll.md).
# The base is driven through an electrodynamic shaker class (actuator preset lab,
# docs/actuator.md); `--set actuator.preset=ideal` keeps the chain and drops the shaker.
description: "The paper's experiment with lab sensors (um noise, 0.5 ms delay) and a lab shaker"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: pll, G: 1.1}
pll: {preset: default}
sensors: {preset: lab}
actuator: {preset: lab}
duration: 120.0
output: {sample_rate: 1000.0}
