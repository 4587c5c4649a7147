# Sourced by every results/*/run.sh: the machine and the commit a run came from, in one place.
#
#   provenance FILE [LINE...]
#
# writes to FILE the commit, whether the code (solvers, workbench, Cargo files) differs from it,
# the date (UTC), the compiler, the CPU, the cores and the load average at the start, then each
# extra LINE (for example "before: <commit>" for an A/B run).
provenance() {
  local file=$1
  shift
  local dirty
  dirty=$(git status --porcelain -- solvers workbench Cargo.toml Cargo.lock 2>/dev/null || echo unknown)
  {
    echo "commit: $(git rev-parse HEAD 2>/dev/null || echo unknown)"
    echo "dirty: $(if [ -z "$dirty" ]; then echo no; elif [ "$dirty" = unknown ]; then echo unknown; else echo yes; fi)"
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "rustc: $(rustc --version)"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //')"
    echo "cores: $(nproc)"
    echo "load at start: $(cut -d' ' -f1-3 /proc/loadavg)"
    local line
    for line in "$@"; do
      echo "$line"
    done
  } > "$file"
}
