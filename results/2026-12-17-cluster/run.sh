#!/usr/bin/env bash
# The README's cluster recipe on a real (single-node) Slurm: submit the array and its afterany
# merge, cancel one task mid-run, see the merge refuse the set naming that shard, recover the
# task by resubmitting its index without N, requeue another cancelled task, merge again, and
# compare the merged rows with an unsharded local run (timing columns and checksums aside).
# Also: a second writer on a running shard, and what an afterok merge does after a failure.
#
# Needs a running Slurm (setup-slurm.sh) and the release binary (cargo build --release -p
# grasp-workbench). Writes the trial into $WORK (default /tmp/graspbench-cluster-trial) and the
# transcript into out/transcript.txt next to this script.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
bin=$repo/target/release/graspbench
script=$repo/sweeps/slurm-array.sh
config=$here/cluster.toml
work=${WORK:-/tmp/graspbench-cluster-trial}
N=4
mkdir -p "$here/out"
transcript=$here/out/transcript.txt
: >"$transcript"
say() { printf '%s\n' "$*" | tee -a "$transcript"; }
run() {
  say "\$ $*"
  "$@" 2>&1 | tee -a "$transcript"
}
jobs_done() { # waits until none of the given job ids is pending or running
  while squeue -h -j "$(
    IFS=,
    echo "$*"
  )" 2>/dev/null | grep -q .; do sleep 1; done
}
journaled() { # tasks journaled in a shard folder
  local f=$1/tasks.csv
  [[ -f $f ]] && echo $(($(wc -l <"$f") - 1)) || echo 0
}
wait_journaled() { # waits until shard folder $1 has journaled at least $2 tasks
  while (($(journaled "$1") < $2)); do sleep 0.05; done
}

rm -rf "$work"
mkdir -p "$work"
cd "$work" # not the repository: the script assumes no working directory
# sbatch runs a copy of the script, far from the repository: the binary is given (sbatch passes
# the environment).
export GRASPBENCH=$bin
R=$work/sweep
mkdir -p "$R/logs"
say "# $(date -u +%Y-%m-%dT%H:%M:%SZ) on $(hostname), $(sinfo -V), $(nproc) cores," \
  "commit $(git -C "$repo" describe --always --dirty)"

say "## 1. unsharded local run"
run "$bin" sweep "$config" --out "$work/local" --threads 1

say "## 2. the recipe: array of $N and an afterany merge"
jid=$(sbatch --parsable --array=1-$N --cpus-per-task=1 --output="$R/logs/slurm-%A_%a.out" \
  "$script" "$config" "$R" $N)
jid=${jid%%;*}
mid=$(sbatch --parsable --dependency=afterany:$jid --output="$R/logs/merge-%j.out" \
  --wrap "$bin merge --out $R/merged $R/shard-*")
mid=${mid%%;*}
say "array job $jid, merge job $mid (afterany:$jid)"

say "## 3. a second writer on running shard 1 (by hand, as a duplicate submission would)"
wait_journaled "$R/shard-1" 1
set +e
SLURM_ARRAY_TASK_ID=1 GRASPBENCH=$bin bash "$script" "$config" "$R" 2>&1 | tee -a "$transcript"
say "exit ${PIPESTATUS[0]}; its log line: $(grep -h 'graspbench: error' "$R/logs/shard-1-of-$N.log")"
set -e

say "## 4. cancel task 2 mid-run"
wait_journaled "$R/shard-2" 1
run scancel "${jid}_2"
sleep 2
say "shard 2 journal: $(journaled "$R/shard-2") tasks; status.json: $(tr -d ' \n' <"$R/shard-2/status.json")"

say "## 5. the array ends, the afterany merge runs and refuses"
jobs_done "$jid" "$mid"
say "merge log: $(cat "$R"/logs/merge-"$mid".out)"
[[ ! -e $R/merged/plan.json ]] && say "nothing merged"

say "## 6. an afterok merge on the failed array never starts"
if ok_id=$(sbatch --parsable --dependency=afterok:$jid --wrap "true" 2>&1); then
  ok_id=${ok_id%%;*}
  sleep 3
  run squeue -h -j "$ok_id" -o "%i %T %r"
  run scancel "$ok_id"
else
  say "sbatch refused it: $ok_id"
fi

say "## 7. recover task 2: resubmit its index alone, without N"
rid=$(sbatch --parsable --array=2 --cpus-per-task=1 --output="$R/logs/slurm-%A_%a.out" \
  "$script" "$config" "$R")
rid=${rid%%;*}
say "resubmitted as $rid"
jobs_done "$rid"
say "shard 2 status.json: $(tr -d ' \n' <"$R/shard-2/status.json")"

say "## 8. cancel and requeue: a new array of one shard of a second sweep, cancelled, requeued"
R2=$work/sweep-requeue
mkdir -p "$R2/logs"
qid=$(sbatch --parsable --array=3 --cpus-per-task=1 --output="$R2/logs/slurm-%A_%a.out" \
  "$script" "$config" "$R2" $N)
qid=${qid%%;*}
wait_journaled "$R2/shard-3" 1
run scancel "${qid}_3"
sleep 2
say "shard 3 journal after the cancel: $(journaled "$R2/shard-3") tasks"
run scontrol requeue "${qid}_3"
sleep 1
jobs_done "$qid"
say "shard 3 status.json: $(tr -d ' \n' <"$R2/shard-3/status.json")"
say "its log: $(grep -c '^== ' "$R2/logs/shard-3-of-$N.log") attempts;" \
  "sessions: $(grep -c '"command"' "$R2/shard-3/provenance.json")"
say "Slurm's log of the task (appended on requeue):"
cat "$R2"/logs/slurm-*_3.out | tee -a "$transcript"
run "$bin" sweep "$config" --out "$work/local-shard-3" --threads 1 --shard 3/$N

say "## 9. merge again (a new afterany merge on the resubmission), report"
m2=$(sbatch --parsable --dependency=afterany:$rid --output="$R/logs/merge-%j.out" \
  --wrap "$bin merge --out $R/merged $R/shard-*")
m2=${m2%%;*}
jobs_done "$m2"
say "merge log: $(cat "$R"/logs/merge-"$m2".out)"
run "$bin" report "$R/merged" --out "$work/report" >/dev/null

say "## 10. merged rows against the local run (timing columns and checksums blanked)"
python3 - "$work/local" "$R/merged" "$work/local-shard-3" "$R2/shard-3" <<'PY' | tee -a "$transcript"
import csv, sys
timing = {"time_us", "prepare_us", "elapsed_ms", "rows_fnv", "traces_fnv", "prepares_fnv",
          "prepare_traces_fnv"}
def contents(d, name):
    with open(f"{d}/{name}", newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return [[("" if h in timing else v) for h, v in zip(header, row)] for row in r]
pairs = [(sys.argv[1], sys.argv[2]), (sys.argv[3], sys.argv[4])]
for a, b in pairs:
    for name in ["rows.csv", "traces.csv", "prepare.csv", "prepare_trace.csv", "tasks.csv"]:
        x, y = contents(a, name), contents(b, name)
        print(f"{b.split('/')[-2]}/{b.split('/')[-1]}/{name}: {len(y)} lines,",
              "identical to the local run" if x == y else f"DIFFERENT ({len(x)} local)")
PY
for shard in "$R/shard-2" "$R2/shard-3"; do
  say "provenance of ${shard#"$work"/} (per session: start, end, Slurm fields, commit):"
  python3 - "$shard/provenance.json" <<'PY' | tee -a "$transcript"
import json, sys
for s in json.load(open(sys.argv[1]))["sessions"]:
    print(" ", s["started"], "resumed" if s["resumed"] else "started",
          "finished", s["finished"], s.get("slurm"), "commit", s["git"]["commit"][:7])
PY
done
# The transcript names no machine paths.
sed -i "s#$repo#REPO#g; s#$work#WORK#g" "$transcript"
