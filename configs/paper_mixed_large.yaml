# The bed the paper used for its pocket-angle experiment (Schmeeckle & Nelson
# 2003, "Hiding and pocket friction angles"): the mixture of paper_mixed.yaml,
# lognormal on a number basis, mean 5 mm, std 2 mm, in a box of 1.00 x 0.10 m
# at the same grains per unit area (1100 grains on 0.20 x 0.05 m: 11,000).
name: paper-mixed-large
seed: 1
domain: {length: 1.00, width: 0.10}
grains: {distribution: lognormal, mean: 0.005, std: 0.002, min: 0.001, max: 0.02}
bed: {count: 11000}
# The forcing and step of paper_mixed.yaml: tau* = 0.12 at u_bar = 0.70 m/s.
forcing: {kind: synthetic, mean: 0.70, intensity: 0.29, integral_time: 0.1}
time: {dt: 2.0e-3, duration: 5.0, output_interval: 0.05}
flux: {spin_up: 0.5}
