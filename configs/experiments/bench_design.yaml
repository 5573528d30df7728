# Design-choice benchmark (experiments/bench_design.py): the same lens and rays under
# alternative implementations, forward and value-and-grad, in one run.
lenses: [us8427765_ex1_compact_f2.1, sony_fe55_f1.8_za_US20150092100_ex1, nikon_z14-30_f4_JP2019008031_ex1]
grid: 512                  # n x n collimated rays (float32)
field_deg: 10.0
repeats: 5
cpu_devices: 0             # 0 = one host device per core
out_dir: figures           # bench_design.json, bench_design.md
