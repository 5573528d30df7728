# Smoke run of experiments/frft_acceptance.py (seconds; writes under build/smoke).
sizes: [256]                 # the smallest N where complex128 meets 1e-10
alphas: [0.15]
out_dir: build/smoke
