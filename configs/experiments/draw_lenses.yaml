# Lens drawings (experiments/draw_lenses.py): meridional ray fans at these field angles
# (omitted: 0, 1/2 and 1 x the paraxial field that reaches the first clear-aperture rim).
out_dir: figures
rays: 11
lenses:
  - {name: us8427765_ex1_compact_f2.1, fields_deg: [0, 8, 13.6]}
  - {name: sony_fe55_f1.8_za_US20150092100_ex1, fields_deg: [0, 10, 20]}
  - {name: canon_rf50_f1.2L_US20190265441_ex2, fields_deg: [0, 10, 20]}
  - {name: canon_rf50_f1.8_US20210263286_ex1, fields_deg: [0, 10, 20]}
  - {name: canon_rf24_f1.8_US20220019061_ex3, fields_deg: [0, 20, 40]}
  - {name: canon_ef50_f1.8_JP1987087922_ex1_spherical, fields_deg: [0, 10, 20]}
  - {name: pentax_dfa50_f1.4_US20190250367_ex1, fields_deg: [0, 10, 20]}
  - {name: nikon_ai28_f1.4d_US5315441_ex1, fields_deg: [0, 18, 36]}
  - {name: nikon_z14-30_f4_JP2019008031_ex1, fields_deg: [0, 30, 50]}
  - {name: dgauss50_US2673491_tronnier_spherical, fields_deg: [0, 11, 22]}
  - {name: telephoto250_sigler_spherical}
  - {name: planoconvex_hyperboloid, fields_deg: [0, 3]}
  - {name: singlet_biconvex_spherical, fields_deg: [0, 5]}
