# Cost vs accuracy of the aspheric root finders (experiments/solver_pareto.py).
# Rays: collimated grid x grid beams filling `fill` x the paraxial entrance pupil at each
# `field_fractions` x the lens's usable field (the last angle at which half of a meridional
# fan of 21 rays still passes, as jaxbokeh.io._plot.default_fields). The rays arriving at
# every aspheric surface come from the float64 reference tracer (jaxbokeh.study.reference_tracer).
lenses: aspheric            # 'aspheric' = every configs/lenses file with an aspheric surface
grid: 64                    # rays per side of each collimated grid
fill: 1.05                  # grid width / entrance-pupil diameter
field_fractions: [0.0, 0.33, 0.67, 1.0]
dtypes: [float32, float64]
methods:                    # label: [solver name in jaxbokeh SOLVERS, proxy kind]
  false_position: [false_position, sphere]
  false_position_plane: [false_position, plane]
  illinois: [illinois, sphere]
  anderson_bjorck: [anderson_bjorck, sphere]
  bisection: [bisection, sphere]
  newton_vertex: [newton_vertex, sphere]
  newton_bracket: [newton_bracket, sphere]
iterations: [1, 2, 3, 4, 5, 6, 7, 8]
repeats: 7                  # timed calls per method and surface (median), interleaved
trace_repeats: 7            # whole-lens jaxbokeh.trace timings (default solver); 0 = skip
reference_bisections: 60    # float64 bisection steps in the sphere-proxy bracket ...
reference_newton: 4         # ... then Newton polishing steps (last step <= 1e-13 mm)
floor_mm: 1.0e-6            # the accuracy target; float32 adds 1 ulp of the hit's largest coordinate
compile_threads: 2
x64: true                   # float64 references (and the float64 rows)
out_dir: figures            # solver_pareto.{json,md,png}, solver_iterations_hist.png
