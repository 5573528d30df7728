base: 1f7cdf2649b94d1179ba32d99970b8df664d2b72
rays: 16
configs: [canon_rf50_on_axis_frft]
out_dir: build/smoke
