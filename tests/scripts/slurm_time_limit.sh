#!/usr/bin/env bash
# Slurm.time_limit: a job that outlives its time limit is killed and reported
# as TIMEOUT. Slow by nature: Slurm's limits are whole minutes (--time=0:05
# becomes 1:00) and slurmctld checks them every 30 s, so this takes 60-95 s.
set -euo pipefail
# shellcheck source=tests/scripts/slurm_lib.sh
source "$(dirname "$0")/slurm_lib.sh"
require_cluster

job=$(submit --time=0:05 -o /dev/null -D /tmp -J amflow-timeout --wrap 'sleep 300')
[ "$(field "$job" TimeLimit)" = 00:01:00 ] || fail "TimeLimit $(field "$job" TimeLimit), expected 00:01:00"
wait_final "$job" 150
got=$(tasks "$job")
# Not an array: the task column is N/A. SIGTERM (KillWait=5 s before SIGKILL)
# ends the batch shell: signal 15 when the shell itself dies of it, or exit
# status 143 (= 128 + 15; squeue shows the raw wait status 36608 = 143 << 8)
# when the signal reaches the shell's child first and the shell reports its
# death. Both are SIGTERM at the time limit; which one wins is a race.
case "$got" in
  "N/A|TIMEOUT|15|TimeLimit" | "N/A|TIMEOUT|36608|TimeLimit") ;;
  *) fail "squeue says '$got', expected 'N/A|TIMEOUT|15|TimeLimit' (or 36608: exit 143)" ;;
esac
[ "$(field "$job" JobState)" = TIMEOUT ] || fail "scontrol: JobState $(field "$job" JobState)"
case "$(field "$job" ExitCode)" in
  0:15 | 143:0) ;;
  *) fail "scontrol: ExitCode $(field "$job" ExitCode), expected 0:15 (or 143:0)" ;;
esac
echo "ok: time limit reported as TIMEOUT after $(field "$job" RunTime)"
