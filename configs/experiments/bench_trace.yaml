# Throughput benchmark of jaxbokeh.trace (experiments/bench_trace.py).
# Rate = rays * surfaces / median wall time of `repeats` runs after the first (compiling) call.
lenses:                     # file stems in configs/lenses ('all' = every file there)
  - canon_ef50_f1.8_JP1987087922_ex1_spherical
  - canon_rf24_f1.8_US20220019061_ex3
  - canon_rf50_f1.2L_US20190265441_ex2
  - canon_rf50_f1.8_US20210263286_ex1
  - dgauss50_US2673491_tronnier_spherical
  - nikon_ai28_f1.4d_US5315441_ex1
  - nikon_z14-30_f4_JP2019008031_ex1
  - pentax_dfa50_f1.4_US20190250367_ex1
  - sony_fe55_f1.8_za_US20150092100_ex1
  - telephoto250_sigler_spherical
  - us8427765_ex1_compact_f2.1
field_deg: 10.0             # collimated grid at this field angle (deg, y-z plane) ...
field_overrides:            # ... except for lenses whose half field is smaller
  telephoto250_sigler_spherical: 4.0
sizes: [512, 1024]          # n: an n x n grid filling the entrance pupil (fill 1.1)
dtypes: [float32, float64]
sizes_float64: [512]        # float64 only at these sizes (omit: all sizes)
modes: [forward, value_and_grad]
repeats: 5
cpu_devices: 0              # host devices for the tracer's sharding; 0 = every core
optiland: true              # also time Optiland's NumPy trace (float64), when installed
optiland_sizes: [512]
optiland_repeats: 3
optiland_tol: 1.0e-9         # Optiland's aspheric Newton tolerance on |z - sag| (mm)
x64: true                   # float64 rows, and Optiland's rays in float64
out_dir: figures            # bench_trace.json, bench_trace.md
