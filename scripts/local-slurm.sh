#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for trying the SLURM paths of pipeline/ (Snakemake's
# slurm executor, pipeline/slurm/submit.sh) without a real cluster. Debian/Ubuntu, as root, no
# systemd needed (the daemons are started directly, so it works in containers).
#
#   scripts/local-slurm.sh install   # apt-get install slurmctld slurmd slurm-client munge
#   scripts/local-slurm.sh start     # munge key, /etc/slurm/slurm.conf, munged, slurmctld, slurmd
#   scripts/local-slurm.sh status    # sinfo
#   scripts/local-slurm.sh stop      # stop the three daemons
#
# The cluster has no accounting database (AccountingStorageType=accounting_storage/none), so
# `sacct` answers nothing: Snakemake's slurm executor must use squeue for job status (see
# docs/cluster.md). One partition, "debug", with this machine's cores and memory.
set -euo pipefail
conf_dir=/etc/slurm
state=/var/spool/slurmctld
spool=/var/spool/slurmd
logs=/var/log/slurm
host="$(hostname -s)"

die() { echo "local-slurm.sh: $*" >&2; exit 1; }
[ "$(id -u)" = 0 ] || die "run as root"

install() {
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
    echo "installed: $(dpkg-query -W -f '${Package} ${Version}\n' slurmctld slurmd slurm-client munge | tr "\n" " ")"
}

write_conf() {
    local cpus mem
    cpus="$(nproc)"
    mem="$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.8 }' /proc/meminfo)"
    mkdir -p "$conf_dir" "$state" "$spool" "$logs"
    cat > "$conf_dir/slurm.conf" <<CONF
# Written by scripts/local-slurm.sh: a one-node cluster on localhost.
ClusterName=local
SlurmctldHost=$host
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$state
SlurmdSpoolDir=$spool
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=$logs/slurmctld.log
SlurmdLogFile=$logs/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=300
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    # No cgroup.conf: slurmd autodetects (a "CgroupPlugin=disabled" line needs SLURM >= 23).
    rm -f "$conf_dir/cgroup.conf"
}

# True when the daemon of this pid file is running.
running() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

start() {
    command -v slurmctld >/dev/null || die "SLURM is not installed; run: $0 install"
    if [ ! -s /etc/munge/munge.key ]; then
        mkdir -p /etc/munge
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
    if ! running /run/munge/munged.pid; then
        if id munge >/dev/null 2>&1; then
            su -s /bin/sh munge -c "munged" || die "munged did not start"
        else
            munged --force || die "munged did not start"
        fi
    fi
    munge -n | unmunge >/dev/null || die "munge does not work (see /var/log/munge/munged.log)"
    write_conf
    running /run/slurmctld.pid || slurmctld || die "slurmctld did not start (see $logs/slurmctld.log)"
    running /run/slurmd.pid || slurmd || die "slurmd did not start (see $logs/slurmd.log)"
    for _ in $(seq 60); do
        if sinfo -h -o '%T' 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'; then
            scontrol update nodename="$host" state=resume >/dev/null 2>&1 || true
            echo "local SLURM up: $(sinfo -h -o '%P %D %T %c cpus')"
            return 0
        fi
        sleep 1
    done
    sinfo || true
    die "the node did not become idle within 60 s (see $logs/slurmd.log and $logs/slurmctld.log)"
}

stop() {
    scontrol shutdown >/dev/null 2>&1 || true
    for f in /run/slurmd.pid /run/slurmctld.pid /run/munge/munged.pid; do
        for _ in $(seq 20); do running "$f" || break; sleep 0.5; done
        if running "$f"; then kill "$(cat "$f")" 2>/dev/null || true; fi
    done
    echo "local SLURM stopped"
}

case "${1:-}" in
    install) install ;;
    start) start ;;
    stop) stop ;;
    status) sinfo ;;
    *) die "usage: $0 install|start|stop|status" ;;
esac
