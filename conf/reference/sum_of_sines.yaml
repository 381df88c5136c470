name: sum_of_sines
amplitudes: [1.0, 0.3]
omegas: [1.0, 3.0]
phases: [0.0, 0.0]
offset: -1.0
