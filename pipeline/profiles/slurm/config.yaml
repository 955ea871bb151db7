# Snakemake 9 profile for a SLURM cluster: `cd pipeline && snakemake --profile profiles/slurm`.
# Needs `pip install snakemake snakemake-executor-plugin-slurm`. Pitfalls: docs/cluster.md.
# Resources: runtime in minutes, mem_mb in MB; a rule's threads become --cpus-per-task.
executor: slurm
jobs: 100                  # jobs queued at once (one per shard at most for inject)
latency-wait: 60           # seconds to wait for outputs on a shared filesystem
retries: 1                 # a killed inject shard resumes from its journal on the retry
rerun-incomplete: true
printshellcmds: true
# slurm-status-command: squeue   # uncomment on a cluster without accounting (no sacct)
# slurm-no-account: true         # ...and with no accounts in the (missing) accounting database
default-resources:
  runtime: 30
  mem_mb: 1000
  # slurm_partition: "short"     # the partition, if the cluster has no default one
  # slurm_account: "myproject"
set-threads:
  inject: 4                # worker threads per shard (one injection per thread)
set-resources:
  relax:
    runtime: 120
  inject:
    runtime: 1440          # 24 h per shard; use more shards rather than longer jobs
    mem_mb: 2000
  merge:
    mem_mb: 4000
  weight:
    mem_mb: 4000
