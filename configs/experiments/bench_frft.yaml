# Speed and accuracy of jaxbokeh.fourier.frft2 (experiments/bench_frft.py), every method,
# against torch-frft when installed (the chirp method also on one device and at `baseline`,
# in alternation). About 5 minutes on the 2-core CI CPU.
sizes: [512, 1024, 2048]                  # N x N complex64 input
methods: [chirp, matrix, direct, dfrft]
dense_max: 1024                           # the O(N^3) methods only up to this N
alpha: 0.15                               # the order (the bokeh range)
repeats: 10                               # timed calls after the first (median)
torch: true                               # also torch-frft, when importable
torch_max: 1024                           # largest N for torch-frft (2048: +3 minutes)
isolate: true                             # each size in a fresh process
x64: true                                 # float64 references; the data path is complex64
cpu_devices: 2                            # host devices (XLA:CPU runs an FFT on one core)
baseline: 8a25870                         # chirp of this commit, timed in alternation
out_dir: figures                          # bench_frft.json, bench_frft.md
