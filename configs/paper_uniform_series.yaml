# The paper's uniform bed driven by a velocity series read from a file
# (forcing.kind: series): the CSV has columns t [s] and u [m/s], the velocity
# at the top of the bed at x = 0, advected downstream at its mean. The file
# shipped here is one realisation of bedsim's synthetic forcing
# (scripts/make_example_series.py): replace it with a measured series.
# `forcing.scale` scales it, as in the paper's Fig. 8.
name: paper-uniform-series
seed: 1
domain: {length: 0.60, width: 0.15}
grains: {distribution: uniform, diameter: 0.0286}
bed: {count: 700}
forcing: {kind: series, file: series/uniform_synthetic.csv}
time: {dt: 2.0e-3, duration: 10.0, output_interval: 0.05}
flux: {spin_up: 0.5}
