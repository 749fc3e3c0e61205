# Fig. 8 on the paper's mixed bed (0.20 x 0.05 m, 5 s): the synthetic series
# of each seed scaled by a constant factor. tau* is 0.12 at scale 1
# (u_bar = 0.70 m/s) and grows as the square of the scale:
# 0.073, 0.087, 0.102, 0.120, 0.145.
base: ../paper_mixed.yaml
axes:
  forcing.scale: [0.78, 0.85, 0.92, 1.0, 1.1]
seeds: 4
bed: shared
output: ../../out/fig8_mixed
