# Fig. 8 on the paper's mixed bed as fig8_mixed.yaml (same beds, series and
# scales: tau* 0.073, 0.087, 0.102, 0.120, 0.145), with the physics the
# single-grain saltation benchmark recommends (docs/validation.md,
# "Single-grain saltation"): the log profile above the bed top and the
# measured restitution law, lift off.
base: ../paper_mixed.yaml
set: {forcing.profile: log, collisions.law: measured}
axes:
  forcing.scale: [0.78, 0.85, 0.92, 1.0, 1.1]
seeds: 4
bed: shared
output: ../../out/fig8_mixed_recommended
