#!/usr/bin/env bash
# Slurm.job_array_smoke: a job array on the fixture's one-node cluster runs
# every task, Slurm reports a task's exit code, and cancelled tasks (running
# and pending) show as such -- all without accounting (slurmdbd).
set -euo pipefail
# shellcheck source=tests/scripts/slurm_lib.sh
source "$(dirname "$0")/slurm_lib.sh"
require_cluster

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
chmod 755 "$tmp"  # the job may run as another user than this script's owner

# --- four tasks write their index; task 3 then fails with exit code 3
cat >"$tmp/task.sh" <<'EOF'
#!/bin/bash
echo "$SLURM_ARRAY_TASK_ID" >"out.$SLURM_ARRAY_TASK_ID"
[ "$SLURM_ARRAY_TASK_ID" != 3 ] || exit 3
EOF
job=$(submit --array=0-3 -D "$tmp" -o "$tmp/slurm-%A_%a.log" -J amflow-smoke "$tmp/task.sh")
wait_final "$job" 60

for i in 0 1 2 3; do
  [ -f "$tmp/out.$i" ] || fail "task $i wrote no file (ls: $(ls "$tmp"))"
  [ "$(cat "$tmp/out.$i")" = "$i" ] || fail "task $i wrote '$(cat "$tmp/out.$i")', not $i"
done
expected="0|COMPLETED|0|None
1|COMPLETED|0|None
2|COMPLETED|0|None
3|FAILED|768|NonZeroExitCode"
got=$(tasks "$job" | sort -n)
[ "$got" = "$expected" ] || fail "squeue says
$got
expected
$expected"
[ "$(field "${job}_3" JobState)" = FAILED ] || fail "scontrol: task 3 is $(field "${job}_3" JobState)"
[ "$(field "${job}_3" ExitCode)" = 3:0 ] || fail "scontrol: task 3 exit code $(field "${job}_3" ExitCode), not 3:0"
[ "$(field "${job}_0" ExitCode)" = 0:0 ] || fail "scontrol: task 0 exit code $(field "${job}_0" ExitCode), not 0:0"

# --- cancelling: one task at a time (%1), so task 0 runs and 1, 2 wait
job=$(submit --array=0-2%1 -D "$tmp" -o /dev/null -J amflow-cancel --wrap 'exec sleep 300')
deadline=$((SECONDS + 30))
until tasks "$job" | grep -q '^0|RUNNING|'; do
  [ $SECONDS -lt $deadline ] || fail "task 0 of $job not running after 30 s: $(tasks "$job")"
  sleep 0.2
done
# A pending task cancelled alone leaves the array: no record of it remains.
scancel "${job}_1"
deadline=$((SECONDS + 10))
while tasks "$job" | grep -q '^1|'; do
  [ $SECONDS -lt $deadline ] || fail "cancelled pending task 1 still listed: $(tasks "$job")"
  sleep 0.2
done
if scontrol -o show job "${job}_1" >/dev/null 2>&1; then
  fail "scontrol still knows the cancelled pending task ${job}_1"
fi
# Cancelling the array: the running task gets SIGTERM, the pending one never runs.
# (`exec`: with the batch shell between, a SIGTERM that reached sleep first
# made the shell exit with status 143 instead of dying of the signal, 15:
# twice in a row in a fresh clone's CI run.)
scancel "$job"
wait_final "$job" 30
expected="0|CANCELLED|15
2|CANCELLED|0"
got=$(tasks "$job" | cut -d'|' -f1-3 | sort -n)
[ "$got" = "$expected" ] || fail "after scancel, squeue says
$got
expected
$expected"
[ "$(field "${job}_0" ExitCode)" = 0:15 ] || fail "scontrol: cancelled task 0 exit code $(field "${job}_0" ExitCode), not 0:15"
echo "ok: job array ran, exit code 3 and cancellations reported"
