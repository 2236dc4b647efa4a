description: "stress: r = 0.3 free decay from a large amplitude: Zeno cascades summed, sticking and separation every half period"
rig: {r: 0.3}
initial: {q1: 0.05, q1_dot: 0.0, q2: 0.05, q2_dot: 0.0}
excitation: {mode: free}
duration: 10.0
output: {sample_rate: 1000.0}
