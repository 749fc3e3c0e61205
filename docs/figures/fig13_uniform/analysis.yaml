made_by: bedsim 0.1.0 (bedsim analyze)
options:
  tau_c: 0.06
  bin_width: 0.5
inputs:
- role: run
  file: out/fig13_uniform/fig13_uniform_000_2b4811cb.nc
  name: fig13_uniform_000_2b4811cb
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_001_ee820386.nc
  name: fig13_uniform_001_ee820386
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_002_3be9efc6.nc
  name: fig13_uniform_002_3be9efc6
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_003_d3e610ff.nc
  name: fig13_uniform_003_d3e610ff
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_004_90861114.nc
  name: fig13_uniform_004_90861114
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_005_5b72c364.nc
  name: fig13_uniform_005_5b72c364
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_006_af1586ae.nc
  name: fig13_uniform_006_af1586ae
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_007_c4962017.nc
  name: fig13_uniform_007_c4962017
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_008_21b5b838.nc
  name: fig13_uniform_008_21b5b838
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_009_a3f30c37.nc
  name: fig13_uniform_009_a3f30c37
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_010_438a5406.nc
  name: fig13_uniform_010_438a5406
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_011_7eeece0f.nc
  name: fig13_uniform_011_7eeece0f
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_012_ac12960e.nc
  name: fig13_uniform_012_ac12960e
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_013_7de0cb02.nc
  name: fig13_uniform_013_7de0cb02
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_014_debaae43.nc
  name: fig13_uniform_014_debaae43
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_015_73b1ea8b.nc
  name: fig13_uniform_015_73b1ea8b
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_016_8b2bb3c0.nc
  name: fig13_uniform_016_8b2bb3c0
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_017_d222bcb1.nc
  name: fig13_uniform_017_d222bcb1
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_018_a81be851.nc
  name: fig13_uniform_018_a81be851
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_019_569fbecb.nc
  name: fig13_uniform_019_569fbecb
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_020_9cfc40df.nc
  name: fig13_uniform_020_9cfc40df
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_021_9f80e9fb.nc
  name: fig13_uniform_021_9f80e9fb
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_022_0b205bdf.nc
  name: fig13_uniform_022_0b205bdf
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_023_ef159e95.nc
  name: fig13_uniform_023_ef159e95
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_024_3add7225.nc
  name: fig13_uniform_024_3add7225
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_025_ed319e53.nc
  name: fig13_uniform_025_ed319e53
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_026_04eb82ed.nc
  name: fig13_uniform_026_04eb82ed
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_027_b0e3aeb7.nc
  name: fig13_uniform_027_b0e3aeb7
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_028_71221052.nc
  name: fig13_uniform_028_71221052
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_029_edb4ebd6.nc
  name: fig13_uniform_029_edb4ebd6
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_030_a3921d72.nc
  name: fig13_uniform_030_a3921d72
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_031_1bf3d09f.nc
  name: fig13_uniform_031_1bf3d09f
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_032_f0c0ecab.nc
  name: fig13_uniform_032_f0c0ecab
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_033_583325ed.nc
  name: fig13_uniform_033_583325ed
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_034_b14f4aa8.nc
  name: fig13_uniform_034_b14f4aa8
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_035_b444b13d.nc
  name: fig13_uniform_035_b444b13d
  seed: 4
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_036_eee723ee.nc
  name: fig13_uniform_036_eee723ee
  seed: 1
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_037_8f0adba6.nc
  name: fig13_uniform_037_8f0adba6
  seed: 2
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_038_8ce787a7.nc
  name: fig13_uniform_038_8ce787a7
  seed: 3
  bedsim_version: 0.1.0
- role: run
  file: out/fig13_uniform/fig13_uniform_039_900333c5.nc
  name: fig13_uniform_039_900333c5
  seed: 4
  bedsim_version: 0.1.0
outputs:
- summary.csv
- ensemble.csv
- summary.nc
- fig07_flux_fig13_uniform_000_2b4811cb.png
- fig07_flux_fig13_uniform_004_90861114.png
- fig07_flux_fig13_uniform_008_21b5b838.png
- fig07_flux_fig13_uniform_012_ac12960e.png
- fig07_flux_fig13_uniform_016_8b2bb3c0.png
- fig07_flux_fig13_uniform_020_9cfc40df.png
- fig07_flux_fig13_uniform_024_3add7225.png
- fig07_flux_fig13_uniform_028_71221052.png
- fig07_flux_fig13_uniform_032_f0c0ecab.png
- fig07_flux_fig13_uniform_036_eee723ee.png
- fig08_phi_tau.png
- fig10_hiding.png
- fig13_amplitude.png
