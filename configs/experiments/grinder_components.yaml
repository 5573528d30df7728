# Which grinder component mottles the bokeh (experiments/grinder_components.py): one render
# per component switched off. The 0.3 nm run behind GrinderParams' 0.1 nm noise default:
# noise_level: 0.3 (writes grinder_components_noise0.3.*).
scene: configs/bokeh/canon_rf50_on_axis_grinder.yaml
rays: null          # rays per side; null: as configured (1024)
noise_level: null   # grinder.noise_level (nm) for every variant; null: as configured
out_dir: figures    # grinder_components.json, grinder_components.md
