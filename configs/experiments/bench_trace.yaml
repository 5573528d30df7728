# Throughput benchmark of jaxbokeh.trace (experiments/bench_trace.py).
# Headline: side by side with Optiland on identical on-axis rays that all pass (issue 15).
optiland_rays: on_axis_valid  # 'grid': Optiland on the throughput grids instead (older runs)
side_lenses: aspheric       # every shipped patent with an aspheric surface
side_size: 512              # n x n on-axis grid ...
side_fill: 0.9              # ... over this fraction of the entrance pupil, kept where all pass
side_repeats: 5             # jaxbokeh's 4 variants (float32/64 x certify on/off), alternated
side_goal: {float32: 30.0, float64: 10.0}
x64_off: true               # also float32 with x64 disabled (subprocess)
# Throughput: rate = rays * surfaces / median wall time of `repeats` runs after the first
# (compiling) call.
lenses:                     # file stems in configs/lenses ('all' = every file there)
  - canon_rf50_f1.2L_US20190265441_ex2
  - dgauss50_US2673491_tronnier_spherical
  - sony_fe55_f1.8_za_US20150092100_ex1
field_deg: 10.0             # collimated grid at this field angle (deg, y-z plane) ...
field_overrides:            # ... except for lenses whose half field is smaller
  telephoto250_sigler_spherical: 4.0
sizes: [512]                # n: an n x n grid filling the entrance pupil (fill 1.1)
dtypes: [float32, float64]
modes: [forward, value_and_grad]
repeats: 3
cpu_devices: 0              # host devices for the tracer's sharding; 0 = every core
optiland: true              # Optiland's NumPy trace (float64), when installed
optiland_sizes: [512]       # (optiland_rays: grid only)
optiland_repeats: 3
optiland_tol: 1.0e-9         # Optiland's aspheric Newton tolerance on |z - sag| (mm)
x64: true                   # float64 rows, and Optiland's rays in float64
out_dir: figures            # bench_trace.json, bench_trace.md
