# Smoke run of experiments/draw_lenses.py (seconds; writes under build/smoke).
rays: 3
lenses:
  - {name: singlet_biconvex_spherical, fields_deg: [0, 5]}
out_dir: build/smoke
