# Smoke run of experiments/bench_cli.py (seconds; writes under build/smoke).
lens: us8427765_ex1_compact_f2.1
commands: [help, info]
variants: [cold]
repeats: 1
baseline: null
timeout_s: 120
out_dir: build/smoke
