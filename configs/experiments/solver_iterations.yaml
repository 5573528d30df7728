# False-position evaluations the shipped aspheres need (experiments/solver_iterations.py):
# the evidence behind the tracer's default iteration counts.
lenses: aspheric                # 'aspheric' = every configs/lenses file with an asphere
grid: 32                        # rays per side of each collimated grid
iterations: [1, 2, 3, 4, 5]     # FalsePosition(k) ...
reference: 12                   # ... against FalsePosition(12) of the same dtype
fields_deg: [0.0, 15.0, 30.0]
x64: true                       # the float64 rows
out_dir: figures                # solver_iterations.json, solver_iterations.md
