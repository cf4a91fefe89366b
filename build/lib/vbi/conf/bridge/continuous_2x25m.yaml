# Two-span continuous beam with the thesis section on both spans
name: continuous_2x25m
type: beam                # 2D Euler-Bernoulli beam (vbi.bridge.beam)
spans: [25.0, 25.0]
E: 2.87e9
I: 2.9
mass_per_length: 2303.0
supports: pinned
damping_ratio: 0.0
n_elements: auto
modes: auto
output_x: auto
