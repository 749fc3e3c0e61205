made_by: bedsim 0.1.0 (bedsim analyze)
options:
  tau_c: 0.06
  bin_width: 0.5
inputs:
- role: run
  file: out/fig8_uniform/fig8_uniform_000_6c9d0a6e.nc
  name: fig8_uniform_000_6c9d0a6e
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_001_ab7605b2.nc
  name: fig8_uniform_001_ab7605b2
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_002_5801bf15.nc
  name: fig8_uniform_002_5801bf15
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_003_aba8f5da.nc
  name: fig8_uniform_003_aba8f5da
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_004_777b6058.nc
  name: fig8_uniform_004_777b6058
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_005_71351d79.nc
  name: fig8_uniform_005_71351d79
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_006_5051396f.nc
  name: fig8_uniform_006_5051396f
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_007_09077fa2.nc
  name: fig8_uniform_007_09077fa2
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_008_d5900061.nc
  name: fig8_uniform_008_d5900061
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_009_f2ba964a.nc
  name: fig8_uniform_009_f2ba964a
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_010_3c50f3a4.nc
  name: fig8_uniform_010_3c50f3a4
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_011_cb2c303a.nc
  name: fig8_uniform_011_cb2c303a
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_012_a2a379ff.nc
  name: fig8_uniform_012_a2a379ff
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_013_c1270bf2.nc
  name: fig8_uniform_013_c1270bf2
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_014_ee59d4a5.nc
  name: fig8_uniform_014_ee59d4a5
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_015_be454407.nc
  name: fig8_uniform_015_be454407
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_016_bc83bf23.nc
  name: fig8_uniform_016_bc83bf23
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_017_0f65bfd4.nc
  name: fig8_uniform_017_0f65bfd4
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_018_ea52d3de.nc
  name: fig8_uniform_018_ea52d3de
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig8_uniform/fig8_uniform_019_35c9587e.nc
  name: fig8_uniform_019_35c9587e
  seed: 4
  bedsim_version: 0.1.0
outputs:
- summary.csv
- ensemble.csv
- summary.nc
- fig07_flux_fig8_uniform_000_6c9d0a6e.png
- fig07_flux_fig8_uniform_004_777b6058.png
- fig07_flux_fig8_uniform_008_d5900061.png
- fig07_flux_fig8_uniform_012_a2a379ff.png
- fig07_flux_fig8_uniform_016_bc83bf23.png
- fig08_phi_tau.png
- fig10_hiding.png
