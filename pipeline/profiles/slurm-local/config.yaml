# Snakemake 9 profile for the one-node SLURM of scripts/local-slurm.sh (no accounting database):
# `cd pipeline && snakemake --profile profiles/slurm-local`. Same as profiles/slurm, plus what a
# cluster without accounting needs: job status from squeue (MinJobAge = 300 s there, so squeue
# still lists finished jobs), no account, and a short first status check for small test runs.
executor: slurm
jobs: 8
latency-wait: 5
retries: 1
rerun-incomplete: true
printshellcmds: true
slurm-status-command: squeue
slurm-no-account: true
slurm-init-seconds-before-status-checks: 5
slurm-keep-successful-logs: true
default-resources:
  runtime: 30
  mem_mb: 500
set-threads:
  inject: 1
