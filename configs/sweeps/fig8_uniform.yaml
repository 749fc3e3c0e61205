# Fig. 8 on the paper's uniform bed (28.6 mm, 0.60 x 0.15 m, 20 s): the one
# synthetic series of each seed scaled by a constant factor. tau* is 0.090 at
# scale 1 (u_bar = 1.20 m/s) and grows as the square of the scale:
# 0.073, 0.090, 0.109, 0.130, 0.152.
base: ../paper_uniform.yaml
axes:
  forcing.scale: [0.9, 1.0, 1.1, 1.2, 1.3]
seeds: 4
bed: shared
output: ../../out/fig8_uniform
