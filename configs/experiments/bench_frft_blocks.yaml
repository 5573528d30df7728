# Row-block sweep of the chirp FrFT (experiments/bench_frft.py with block_sweep): one axis of
# an N x N complex64 array at alpha 0.15, for several row-block sizes.
sizes: [512, 1024, 2048]
repeats: 10
block_sweep: true
x64: true
out_dir: figures                          # bench_frft_blocks.json
