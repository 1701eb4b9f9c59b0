# Default workflow profile (picked up automatically by `snakemake` from profiles/default/):
# this machine, 2 cores, local execution.
cores: 2
rerun-incomplete: true
show-failed-logs: true
keep-going: false
# the default rerun triggers (mtime, params, input, software-env, code): changing one case's entry
# in config/config.yaml reruns only that case's jobs
