# Latency of the jaxbokeh command in fresh processes (experiments/bench_cli.py): --help,
# info, trace of 10 rays and of 512^2 rays, cold and with the user caches warm, alternated;
# the baseline commit's --help and info beside them. About 6 minutes on the 2-core CPU.
lens: sony_fe55_f1.8_za_US20150092100_ex1   # 5 aspheres (the issue's lens)
commands: [help, info, trace_10, trace_512]  # also: render (the default bokeh config)
variants: [cold, tune cache, tune + XLA cache]
repeats: 2                                   # rounds, every case once per round
baseline: d42be2f                            # main before issue 15's CLI work
baseline_commands: [help, info]
timeout_s: 300                               # per command
out_dir: figures                             # bench_cli.json, bench_cli.md
