# Tuned per-asphere iteration counts against the fixed defaults (experiments/bench_tuned.py).
lenses: aspheric   # 'aspheric' = every configs/lenses file with an aspheric surface, or a list
grid: 512          # rays per side at 10 deg
repeat: 5          # timed runs after one compile (best of)
x64: true          # the float64 rows and the Bisection(60) reference
out_dir: figures   # bench_tuned.json, bench_tuned.md
