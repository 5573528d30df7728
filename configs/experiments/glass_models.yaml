# n_d/V_d dispersion models against every catalog glass (experiments/glass_models.py).
wavelengths_nm: [400, 700, 10]   # first, last, step: where each model's error is taken
x64: true
out_dir: figures                 # glass_models.json, glass_models.md, glass_models.png
