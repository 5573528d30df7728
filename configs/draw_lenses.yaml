# Lens drawings (experiments/draw_lenses.py): meridional ray fans at these field angles.
out_dir: figures
rays: 11
lenses:
  - {name: us8427765_ex1_compact_f2.1, fields_deg: [0, 8, 13.6]}
  - {name: sony_fe55_f1.8_za_US20150092100_ex1, fields_deg: [0, 10, 20]}
  - {name: canon_rf50_f1.2L_US20190265441_ex2, fields_deg: [0, 10, 20]}
  - {name: nikon_z14-30_f4_JP2019008031_ex1, fields_deg: [0, 30, 50]}
  - {name: planoconvex_hyperboloid, fields_deg: [0, 3]}
