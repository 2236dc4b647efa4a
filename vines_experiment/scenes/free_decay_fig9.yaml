description: "Fig. 9 initial conditions (v, w, v', w') = (1.3501, -0.6667, 0.0602, 0.0602), free decay (E = 0), Table 1 rig, 5 s"
rig: {M: 3.807, c: 2.53, k: 11680.0, m: 0.032, b: 0.015, r: 0.65}
initial:
  normalized: {v: 1.3501, w: -0.6667, v_prime: 0.0602, w_prime: 0.0602}
excitation: {mode: free}
duration: 5.0
output: {sample_rate: 1000.0}
