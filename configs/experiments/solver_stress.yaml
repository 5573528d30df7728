# Where the aspheric root finders fail (experiments/solver_stress.py): every method on the
# stress set, local (asphere_hit) and whole lenses (trace). Over an hour on 2 cores.
stress_set: configs/stress/stress_set.yaml
methods:
  solvers: [false_position, illinois, anderson_bjorck, bisection, newton_vertex, newton_bracket]
  plane_proxy: [false_position]   # also with plane-slab proxies (rebuild_proxies(kind='plane'))
  iterations: [2, 3, 4, 8]
  dtypes: [float32, float64]
# tolerance: 1e-9 mm float64; 1e-6 mm + 1 ulp of the largest coordinate (+ the sag's
# float32 floor) float32 (jaxbokeh.study._stress.tolerance)
max_rays_per_family: null         # null: as in the stress set
whole_lens_grid: null             # rays per side of the whole-lens grids; null: as in the set
x64: true
out_dir: figures                  # solver_stress.json, solver_stress.md
