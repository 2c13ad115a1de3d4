#!/usr/bin/env bash
# A single-node Slurm cluster on this machine (as root), for tests/testsuite/run/slurm.rs and for trying
# `terrabench slurm` without a cluster: munged, slurmctld and slurmd on localhost, one
# partition `debug` with every core, no accounting database (`terrabench slurm status`
# needs none). Debian's `slurm-wlm` and `munge` packages provide the daemons.
#
#   scripts/slurm-single-node.sh start   # write slurm.conf, start the daemons, wait for idle
#   scripts/slurm-single-node.sh stop    # stop the daemons `start` started
#   scripts/slurm-single-node.sh status  # sinfo
#
# SLURM_CONF_DIR (default /etc/slurm) is where slurm.conf goes; an existing slurm.conf not
# written by this script is kept as slurm.conf.orig-<date> before it is replaced.
set -euo pipefail

CONF_DIR=${SLURM_CONF_DIR:-/etc/slurm}
CONF="$CONF_DIR/slurm.conf"
STATE=/var/spool/slurmctld
SPOOL=/var/spool/slurmd
LOGS=/var/log/slurm
RUN=/run/slurm-single-node
MARK="# written by terrabench scripts/slurm-single-node.sh"

write_conf() {
    local cpus mem_mb
    cpus=$(nproc)
    # RealMemory a little under the machine's, so slurmd never sees less than configured.
    mem_mb=$(awk '/MemTotal/ {printf "%d", $2 / 1024 * 0.9}' /proc/meminfo)
    mkdir -p "$CONF_DIR" "$STATE" "$SPOOL" "$LOGS" "$RUN"
    if [[ -f "$CONF" ]] && ! grep -qF "$MARK" "$CONF"; then
        cp "$CONF" "$CONF.orig-$(date +%Y%m%d%H%M%S)"
    fi
    cat >"$CONF" <<EOF
$MARK
ClusterName=terrabench
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$STATE
SlurmdSpoolDir=$SPOOL
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$LOGS/slurmctld.log
SlurmdLogFile=$LOGS/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# Finished jobs stay visible to squeue for a while (terrabench slurm status reads it).
MinJobAge=600
SlurmdTimeout=60
NodeName=localhost CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if [[ ! -s /etc/munge/munge.key ]]; then
        if command -v mungekey >/dev/null; then
            mungekey --create --force
        else
            dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
        fi
    fi
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
        if id munge >/dev/null 2>&1; then
            su -s /bin/sh munge -c "munged --force"
        else
            munged --force
        fi
        echo munged >>"$RUN/started"
    fi
    for _ in $(seq 50); do
        munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
        sleep 0.1
    done
    echo "munged did not start (see /var/log/munge/munged.log)" >&2
    return 1
}

start() {
    local t0=$SECONDS
    write_conf
    start_munge
    if ! scontrol ping 2>/dev/null | grep -q UP; then
        # -c: start with an empty queue (this is a test cluster).
        slurmctld -c
        echo slurmctld >>"$RUN/started"
    fi
    if [[ ! -f "$RUN/slurmd.pid" ]] || ! kill -0 "$(cat "$RUN/slurmd.pid")" 2>/dev/null; then
        slurmd -c
        echo slurmd >>"$RUN/started"
    fi
    for _ in $(seq 120); do
        if sinfo -h -N -o '%t' 2>/dev/null | grep -qx 'idle\|mix\|alloc'; then
            echo "single-node Slurm cluster up in $((SECONDS - t0)) s:"
            sinfo
            return 0
        fi
        # A node left down/drained by an earlier run is brought back.
        scontrol update NodeName=localhost State=RESUME >/dev/null 2>&1 || true
        sleep 0.5
    done
    echo "the node did not become idle within 60 s; sinfo says:" >&2
    sinfo -N -l >&2 || true
    tail -n 20 "$LOGS/slurmctld.log" "$LOGS/slurmd.log" >&2 || true
    return 1
}

stop_pid() {
    local file=$1
    if [[ -f "$file" ]]; then
        local pid
        pid=$(cat "$file")
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        rm -f "$file"
    fi
}

# Stops only the daemons `start` started (a munged that was already running is kept).
stop() {
    local started=""
    [[ -f "$RUN/started" ]] && started=$(cat "$RUN/started")
    if grep -qx slurmd <<<"$started"; then stop_pid "$RUN/slurmd.pid"; fi
    if grep -qx slurmctld <<<"$started"; then stop_pid "$RUN/slurmctld.pid"; fi
    if grep -qx munged <<<"$started"; then stop_pid /run/munge/munged.pid; fi
    rm -f "$RUN/started"
}

case "${1:-}" in
    start) start ;;
    stop) stop ;;
    status) sinfo ;;
    *)
        echo "usage: $0 start|stop|status" >&2
        exit 2
        ;;
esac
