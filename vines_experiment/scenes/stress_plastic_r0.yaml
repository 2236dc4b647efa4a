description: "stress: plastic impacts (r = 0): every impact sticks at once, separation when the wall would pull; forced at G = 1.1"
rig: {r: 0.0}
initial: {q1: 0.05, q1_dot: 0.0, q2: 0.05, q2_dot: 0.0}
excitation: {mode: fixed, G: 1.1, Omega: 0.9901}
duration: 10.0
output: {sample_rate: 1000.0}
