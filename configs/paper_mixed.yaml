# The paper's mixed grain-size bed (Schmeeckle & Nelson 2003, "Simulations"):
# lognormal on a number basis, mean 5 mm, std 2 mm, L = 0.20 m, W = 0.05 m.
name: paper-mixed
seed: 1
domain: {length: 0.20, width: 0.05}
grains: {distribution: lognormal, mean: 0.005, std: 0.002, min: 0.001, max: 0.02}
bed: {count: 1100}
# Forcing for `bedsim run`: synthetic turbulence with the paper's intensity
# (0.29) and an integral time of 0.1 s; u_bar = 0.70 m/s gives u* = 0.17 u_bar
# = 0.118 m/s and tau* = 0.12 with the bed's D50 of about 7 mm.
forcing: {kind: synthetic, mean: 0.70, intensity: 0.29, integral_time: 0.1}
# Time step 2 ms: over an ensemble of 8 beds and series (benchmarks/dt.md),
# the flux and the number of grains moving at 2 ms differ from 0.1 ms by no
# more than two runs at 0.1 ms differ from each other (the chaotic spread),
# the analytic cases hold there (tests), and it runs 12 times faster.
time: {dt: 2.0e-3, duration: 5.0, output_interval: 0.01}
# The first 0.5 s, while the bed's first grains are set moving, are left out
# of phi_s_mean (and of the means of `bedsim analyze`).
flux: {spin_up: 0.5}
