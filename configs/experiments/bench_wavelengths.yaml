# Monochromatic vs per-ray wavelengths (experiments/bench_wavelengths.py), float32.
lenses:
  - sony_fe55_f1.8_za_US20150092100_ex1    # 8 catalog glasses (HOYA)
  - canon_rf50_f1.2L_US20190265441_ex2     # OHARA catalog + two nd/vd-model glasses
  - nikon_z14-30_f4_JP2019008031_ex1       # nd/vd model only
grid: 512          # rays per side at 10 deg
repeat: 5          # timed runs after one compile (best of)
cpu_devices: 0     # host devices (0: every core)
out_dir: figures   # bench_wavelengths.json, bench_wavelengths.md
