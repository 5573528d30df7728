# FrFT acceptance on held-out closed forms (experiments/frft_acceptance.py): worst relative
# L2 error per family against 1e-5 (complex64) and 1e-10 (complex128).
sizes: [256, 1024]                          # grid sizes N
alphas: [0.1, 0.15, 0.2, 0.5, 1.3, -0.15]   # orders
seed: 2026                                  # the random cases are drawn from it
x64: true                                   # float64 references and the complex128 path
out_dir: figures                            # frft_acceptance.json, frft_acceptance.md
