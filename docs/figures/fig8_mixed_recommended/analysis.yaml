made_by: bedsim 0.1.0 (bedsim analyze)
options:
  tau_c: 0.06
  bin_width: 0.5
  fig10_grains: top
inputs:
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_000_8e0826fd.nc
  name: fig8_mixed_recommended_000_8e0826fd
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_001_4e3b88ba.nc
  name: fig8_mixed_recommended_001_4e3b88ba
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_002_fd89d223.nc
  name: fig8_mixed_recommended_002_fd89d223
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_003_38c73fd5.nc
  name: fig8_mixed_recommended_003_38c73fd5
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_004_4c0fdecf.nc
  name: fig8_mixed_recommended_004_4c0fdecf
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_005_91652e24.nc
  name: fig8_mixed_recommended_005_91652e24
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_006_f964aeea.nc
  name: fig8_mixed_recommended_006_f964aeea
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_007_5feccfa5.nc
  name: fig8_mixed_recommended_007_5feccfa5
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_008_7c255971.nc
  name: fig8_mixed_recommended_008_7c255971
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_009_827a2a9c.nc
  name: fig8_mixed_recommended_009_827a2a9c
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_010_a2ab6270.nc
  name: fig8_mixed_recommended_010_a2ab6270
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_011_991a438f.nc
  name: fig8_mixed_recommended_011_991a438f
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_012_777b6058.nc
  name: fig8_mixed_recommended_012_777b6058
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_013_71351d79.nc
  name: fig8_mixed_recommended_013_71351d79
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_014_5051396f.nc
  name: fig8_mixed_recommended_014_5051396f
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_015_09077fa2.nc
  name: fig8_mixed_recommended_015_09077fa2
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_016_d5900061.nc
  name: fig8_mixed_recommended_016_d5900061
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_017_f2ba964a.nc
  name: fig8_mixed_recommended_017_f2ba964a
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_018_3c50f3a4.nc
  name: fig8_mixed_recommended_018_3c50f3a4
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_mixed_recommended/fig8_mixed_recommended_019_cb2c303a.nc
  name: fig8_mixed_recommended_019_cb2c303a
  seed: 4
  bedsim_version: 0.1.0
outputs:
- summary.csv
- ensemble.csv
- summary.nc
- fig07_flux_fig8_mixed_recommended_000_8e0826fd.png
- fig07_flux_fig8_mixed_recommended_004_4c0fdecf.png
- fig07_flux_fig8_mixed_recommended_008_7c255971.png
- fig07_flux_fig8_mixed_recommended_012_777b6058.png
- fig07_flux_fig8_mixed_recommended_016_d5900061.png
- fig08_phi_tau.png
- fig10_hiding.png
