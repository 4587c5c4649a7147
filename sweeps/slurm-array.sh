#!/usr/bin/env bash
# One shard of a sweep per Slurm array task (README, "Shards and clusters"):
#
#   sbatch --array=1-N [--partition=P --account=A --mem=M --time=T --cpus-per-task=C] \
#     [--output=RESULTS/logs/slurm-%A_%a.out] sweeps/slurm-array.sh CONFIG.toml RESULTS [N]
#
# Array index I runs shard I of N into RESULTS/shard-I, resuming it if it was started (a
# requeued or resubmitted task continues where the last one stopped); index 0 runs shard N, so
# --array=0-(N-1) works too. N is never the size of this submission: it is the third argument,
# or, when left out, read from the shard folders already in RESULTS — so a failed task is
# resubmitted with `sbatch --array=I sweeps/slurm-array.sh CONFIG.toml RESULTS`.
# graspbench itself locks a shard folder: a second job on the same shard exits with one line.
#
# CONFIG and RESULTS may be relative to the directory sbatch is run from; the script assumes no
# other working directory. The binary: $GRASPBENCH if set, else target/release/graspbench of the
# repository holding this script (run by hand; sbatch runs a copy of the script kept elsewhere),
# else of $SLURM_SUBMIT_DIR (submitted from the repository root), else graspbench on PATH (build
# it once on the login node: cargo build --release -p grasp-workbench). Each attempt's output is
# appended to RESULTS/logs/shard-I-of-N.log; Slurm's own messages (cancellations, time and memory
# limits) go to its --output file, appended on requeue. The #SBATCH lines below are defaults;
# options on the sbatch command line override them. Needs bash >= 4.2, no Slurm to run by hand:
#   SLURM_ARRAY_TASK_ID=3 bash sweeps/slurm-array.sh CONFIG.toml RESULTS 8
#SBATCH --job-name=graspbench-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --open-mode=append
set -euo pipefail

die() {
  echo "slurm-array.sh: $*" >&2
  exit 2
}
abs() {
  case $1 in
    /*) printf '%s\n' "$1" ;;
    *) printf '%s\n' "$PWD/$1" ;;
  esac
}

[[ $# -eq 2 || $# -eq 3 ]] || die "usage: slurm-array.sh CONFIG.toml RESULTS_DIR [N]"
config=$(abs "$1")
results=$(abs "$2")
[[ -f $config ]] || die "no config file $config"
i=${SLURM_ARRAY_TASK_ID:-}
[[ $i =~ ^[0-9]+$ ]] ||
  die "SLURM_ARRAY_TASK_ID is '$i': submit with sbatch --array=..., or set it to run one shard by hand"

# N of every shard already started in RESULTS (plan.json holds "shard": [I, N]).
started_n() {
  local f
  for f in "$results"/shard-*/plan.json; do
    [[ -f $f ]] || continue
    tr -d ' \t\r\n' <"$f" | grep -o '"shard":\[[0-9]*,[0-9]*\]' | head -n 1 |
      sed 's/.*,\([0-9]*\)\]$/\1/' || true
  done | sort -u
}
n=
if [[ $# -eq 3 ]]; then
  n=$3
  [[ $n =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, got '$n'"
fi
known=$(started_n)
if [[ -n $known ]]; then
  [[ $known != *$'\n'* ]] || die "the shards in $results disagree on N: $(echo $known)"
  if [[ -z $n ]]; then
    n=$known
  elif [[ $n != "$known" ]]; then
    die "N = $n, but the shards already in $results are shards of $known"
  fi
fi
[[ -n $n ]] || die "give N, the number of shards: no shard of $results has started yet"
if ((i == 0)); then
  shard=$n
else
  shard=$i
fi
((shard <= n)) || die "array index $i is outside 0..$n (N = $n shards)"

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ -n ${GRASPBENCH:-} ]]; then
  bin=$(abs "$GRASPBENCH")
elif [[ -x $here/../target/release/graspbench ]]; then
  bin=$here/../target/release/graspbench
elif [[ -n ${SLURM_SUBMIT_DIR:-} && -x $SLURM_SUBMIT_DIR/target/release/graspbench ]]; then
  bin=$SLURM_SUBMIT_DIR/target/release/graspbench
elif command -v graspbench >/dev/null 2>&1; then
  bin=$(command -v graspbench)
else
  die "no graspbench binary: build it (cargo build --release -p grasp-workbench) or set GRASPBENCH"
fi
[[ -x $bin ]] || die "$bin is not an executable (GRASPBENCH)"

out=$results/shard-$shard
mkdir -p "$results/logs"
log=$results/logs/shard-$shard-of-$n.log
echo "slurm-array.sh: array index $i runs shard $shard/$n into $out; log $log" >&2
exec >>"$log" 2>&1
echo "== $(date -u +%Y-%m-%dT%H:%M:%SZ) $(hostname) job ${SLURM_JOB_ID:-none}" \
  "(array ${SLURM_ARRAY_JOB_ID:-none}, index $i, restart ${SLURM_RESTART_COUNT:-0}): shard $shard/$n"
# A folder with a plan was started before: resume it. Two jobs deciding at once is safe, as
# graspbench takes the folder's lock before it reads the plan, and refuses the second.
resume=()
if [[ -f $out/plan.json ]]; then
  resume=(--resume)
fi
# ${resume[@]+...}: an empty array under set -u aborts bash < 4.4.
"$bin" sweep "$config" --out "$out" --shard "$shard/$n" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" ${resume[@]+"${resume[@]}"}
