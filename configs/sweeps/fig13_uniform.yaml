# Fig. 13: the uniform bed under a sinusoid of mean 1.20 m/s and period 0.5 s
# for 6 s, with the amplitude (a fraction of the mean) from 0 to 0.9. A
# sinusoid does not depend on the seed, so each seed builds its own bed.
base: ../paper_uniform.yaml
set:
  forcing: {kind: sinusoid, mean: 1.20, period: 0.5}
  time.duration: 6.0
axes:
  forcing.amplitude: {start: 0.0, stop: 0.9, num: 10}
seeds: 4
bed: per-member
output: ../../out/fig13_uniform
