description: "stress: r = 1, c = 0, E = 0: energy is conserved over thousands of impacts"
rig: {c: 0.0, r: 1.0}
initial: {q1: 0.02, q1_dot: 0.0, q2: 0.015, q2_dot: 0.3}
excitation: {mode: free}
duration: 60.0
output: {sample_rate: 100.0}
