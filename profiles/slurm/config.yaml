# SLURM profile: snakemake --workflow-profile profiles/slurm
# Needs the executor plugin: pip install snakemake-executor-plugin-slurm
# Every job is one sbatch submission; the resources below are per rule (mem in MB, runtime in minutes).
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
rerun-incomplete: true
show-failed-logs: true
default-resources:
  # slurm_partition: compute  # uncomment and set your partition (default: the cluster's)
  # slurm_account: mylab       # uncomment and set your account if the cluster needs one
  mem_mb: 2000
  runtime: 30
  cpus_per_task: 1
set-resources:
  synth:
    mem_mb: 2000
    runtime: 30
  synth_stereo:
    mem_mb: 2000
    runtime: 20
  skeletonize:
    mem_mb: 1000
    runtime: 30
  skeletonize_full:
    mem_mb: 3000
    runtime: 60
    cpus_per_task: 2
  browse_skeleton:
    mem_mb: 1500
  features:
    mem_mb: 2000
  sweep:
    mem_mb: 3000
    runtime: 30
    cpus_per_task: 2
  overlay:
    mem_mb: 1000
  figure:
    mem_mb: 2000
set-threads:
  sweep: 2
