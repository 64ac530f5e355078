#!/usr/bin/env bash
# Submit a marcopolo Monte Carlo batch to Slurm: an array of N shards
# (batch.sbatch), then a job that waits for all of them (afterok), concatenates
# the shards into OUTDIR/runs.jsonl and runs `report` with --png.
#
#   scripts/slurm/submit.sh SCENARIO --seeds A..B --tasks N [--out DIR] [--bin PATH] [-- SBATCH_OPTION...]
#
# Prints the array's job id and the report job's id, one per line. Extra
# options after `--` go to both sbatch calls (--partition, --time, --account…).
set -euo pipefail

usage() {
    echo "usage: $0 SCENARIO --seeds A..B --tasks N [--out DIR] [--bin PATH] [-- SBATCH_OPTION...]" >&2
    [ -n "${1:-}" ] && echo "error: $1" >&2
    exit 2
}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
scenario="" seeds="" tasks="" out="slurm-out" bin=""
extra=()
while [ "$#" -gt 0 ]; do
    case "$1" in
        --seeds) [ "$#" -ge 2 ] || usage "--seeds needs A..B"; seeds=$2; shift 2 ;;
        --tasks) [ "$#" -ge 2 ] || usage "--tasks needs a number"; tasks=$2; shift 2 ;;
        --out) [ "$#" -ge 2 ] || usage "--out needs a directory"; out=$2; shift 2 ;;
        --bin) [ "$#" -ge 2 ] || usage "--bin needs a path"; bin=$2; shift 2 ;;
        -h|--help) usage ;;
        --) shift; extra=("$@"); break ;;
        -*) usage "unknown option $1" ;;
        *) [ -z "$scenario" ] || usage "more than one scenario ($scenario, $1)"; scenario=$1; shift ;;
    esac
done
[ -n "$scenario" ] || usage "no scenario given"
[ -f "$scenario" ] || usage "scenario $scenario is not a file"
[[ "$seeds" =~ ^[0-9]+\.\.[0-9]+$ ]] || usage "--seeds must be A..B (got '${seeds}')"
[ "${seeds%%..*}" -lt "${seeds##*..}" ] || usage "--seeds $seeds is empty"
[[ "$tasks" =~ ^[1-9][0-9]*$ ]] || usage "--tasks must be a positive number (got '${tasks}')"
if [ -z "$bin" ]; then
    bin=$(command -v marcopolo || true)
    [ -n "$bin" ] || usage "marcopolo is not on PATH; pass --bin PATH"
fi
[ -x "$bin" ] || usage "--bin $bin is not executable"
command -v sbatch >/dev/null || usage "sbatch is not on PATH"

# The jobs may start in another directory: give them absolute paths.
mkdir -p "$out"
out=$(cd "$out" && pwd)
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

array=$(sbatch --parsable --array="0-$((tasks - 1))" \
    --output="$out/slurm-%A_%a.out" "${extra[@]}" \
    "$here/batch.sbatch" "$bin" "$scenario" "$seeds" "$out")
array=${array%%;*}

# The report job: its script comes on stdin, with every value quoted.
report=$(sbatch --parsable --dependency="afterok:$array" \
    --job-name=marcopolo-report --output="$out/slurm-%j-report.out" "${extra[@]}" <<SCRIPT
#!/usr/bin/env bash
set -euo pipefail
out=$(printf %q "$out")
shards=()
for i in \$(seq 0 $((tasks - 1))); do
    [ -f "\$out/runs-\$i.jsonl" ] || { echo "missing shard \$out/runs-\$i.jsonl" >&2; exit 1; }
    shards+=("\$out/runs-\$i.jsonl")
done
cat "\${shards[@]}" > "\$out/runs.jsonl.tmp"
mv "\$out/runs.jsonl.tmp" "\$out/runs.jsonl"
$(printf %q "$bin") report "\$out/runs.jsonl" --scenario $(printf %q "$scenario") --png "\$out/capture.png" | tee "\$out/report.txt"
SCRIPT
)
report=${report%%;*}
echo "$array"
echo "$report"
