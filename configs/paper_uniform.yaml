# The paper's uniform bed: D = 28.6 mm, L = 0.60 m, W = 0.15 m.
name: paper-uniform
seed: 1
domain: {length: 0.60, width: 0.15}
grains: {distribution: uniform, diameter: 0.0286}
bed: {count: 700}
# The first 0.5 s, while the bed's first grains are set moving, are left out
# of phi_s_mean (and of the means of `bedsim analyze`).
flux: {spin_up: 0.5}
