made_by: bedsim 0.1.0 (bedsim analyze)
options:
  tau_c: 0.06
  bin_width: 0.5
  fig10_grains: top
inputs:
- role: run
  file: out/paper_mixed/run.nc
  name: paper-mixed
  seed: 1
  bedsim_version: 0.1.0
- role: tilt_before
  file: out/paper_mixed/tilt_before.nc
  name: paper-mixed
  seed: 1
  bedsim_version: 0.1.0
- role: tilt_after
  file: out/paper_mixed/tilt_after.nc
  name: paper-mixed
  seed: 1
  bedsim_version: 0.1.0
outputs:
- summary.csv
- fig07_flux_paper-mixed.png
- fig08_phi_tau.png
- fig10_hiding.png
- fig11_pocket_angle.png
- fig12_hiding_pocket.png
