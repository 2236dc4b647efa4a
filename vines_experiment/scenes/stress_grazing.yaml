description: "stress: undamped LO whose amplitude exceeds b by 1e-12 relative: a grazing contact at 1e-6 of the typical impact speed"
rig: {c: 0.0, r: 0.65}
initial: {q1: 0.0, q1_dot: 0.8308473557799781, q2: 0.0, q2_dot: 0.0}   # b (1 + 1e-12) omega0
excitation: {mode: free}
duration: 2.0
output: {sample_rate: 10000.0}
