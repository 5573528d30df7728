sizes: [64]
repeats: 2
block_sweep: true
out_dir: build/smoke
