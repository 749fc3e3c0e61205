# The paper's uniform bed: D = 28.6 mm, L = 0.60 m, W = 0.15 m.
name: paper-uniform
seed: 1
domain: {length: 0.60, width: 0.15}
grains: {distribution: uniform, diameter: 0.0286}
bed: {count: 700}
# Synthetic turbulence with the paper's intensity (0.29) and an integral time
# of 0.1 s; u_bar = 1.20 m/s gives u* = 0.17 u_bar = 0.204 m/s and
# tau* = 0.090 on 28.6 mm grains (forcing.scale multiplies both).
forcing: {kind: synthetic, mean: 1.20, intensity: 0.29, integral_time: 0.1}
# 20 s, as the paper ran this bed, at the mixed bed's 2 ms step.
time: {dt: 2.0e-3, duration: 20.0, output_interval: 0.05}
# The first 0.5 s, while the bed's first grains are set moving, are left out
# of phi_s_mean (and of the means of `bedsim analyze`).
flux: {spin_up: 0.5}
