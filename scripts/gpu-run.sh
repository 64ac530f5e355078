#!/usr/bin/env bash
# The prepared GPU run: everything one short call on a bare GPU machine needs.
#
#   scripts/gpu-run.sh --prepare      here (Rust, network): build the stripped
#                                     `gpu-run` binary and download Debian's
#                                     libvulkan1 into gpu-run/ (git-ignored)
#   scripts/gpu-run.sh OUT [--quick]  there (no Rust, no network): unpack the
#                                     loader, find the driver's ICD, then write
#                                     every result as a file under OUT
#
# A run writes OUT/adapters.json (what wgpu sees, the limits the backend uses),
# OUT/bench-fields.jsonl (`bench fields --backend cpu,gpu`, one JSON row per size
# with the per-kernel cost model), OUT/parity.json (every field, CPU vs GPU, on a
# world with tracks), OUT/load.json (`bench load` against `serve --backend gpu`)
# and OUT/run.log, and exits non-zero when any part fails (the others still run).
# --quick uses small sizes so the whole run finishes in about a minute on a
# software adapter (lavapipe): what CI does to prove the script.
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
kit="${MARCOPOLO_GPU_KIT:-$root/gpu-run}"

die() { echo "gpu-run: $*" >&2; exit 2; }

prepare() {
    set -e
    cd "$root"
    cargo build --profile gpu-run --locked --bin marcopolo
    mkdir -p "$kit"
    cp target/gpu-run/marcopolo "$kit/marcopolo"
    cp scripts/gpu/*.toml "$kit/"
    # The Vulkan loader as a .deb, unpacked at run time: the GPU machine may
    # have the driver's ICD but no loader, and no network to fetch one.
    rm -f "$kit"/libvulkan1_*.deb
    local lists="${TMPDIR:-/tmp}/marcopolo-apt-amd64"
    mkdir -p "$lists/partial"
    local o=(-oAPT::Architecture=amd64 -oAPT::Architectures=amd64 "-oDir::State::Lists=$lists")
    if ! (cd "$kit" && apt-get "${o[@]}" download libvulkan1 2>/dev/null); then
        apt-get "${o[@]}" update -qq
        (cd "$kit" && apt-get "${o[@]}" download libvulkan1)
    fi
    ls -l "$kit"
    du -sh "$kit"
}

# The loader from the kit (unpacked once into the kit), and the NVIDIA ICD
# from the usual places when the environment names none.
vulkan_env() {
    local deb
    deb="$(ls "$kit"/libvulkan1_*.deb 2>/dev/null | head -n1)"
    [ -n "$deb" ] || die "no libvulkan1 .deb in $kit: run --prepare first"
    if [ ! -d "$kit/vulkan" ]; then
        if command -v dpkg >/dev/null; then
            dpkg -x "$deb" "$kit/vulkan"
        else
            # A .deb is an ar archive holding data.tar.*.
            mkdir -p "$kit/vulkan" && (cd "$kit/vulkan" && ar x "$deb" && tar xf data.tar.*)
        fi
    fi
    local libdir
    libdir="$(dirname "$(find "$kit/vulkan" -name 'libvulkan.so.1' | head -n1)")"
    export LD_LIBRARY_PATH="$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    if [ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ]; then
        local icd
        for icd in /usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json \
                   /usr/share/vulkan/icd.d/nvidia_icd.json \
                   /etc/vulkan/icd.d/nvidia_icd.json; do
            if [ -f "$icd" ]; then export VK_DRIVER_FILES="$icd"; break; fi
        done
    fi
    echo "loader: $libdir; driver files: ${VK_DRIVER_FILES:-${VK_ICD_FILENAMES:-the loader search path}}"
}

# Runs one part, its stdout to OUT/FILE, its stderr to the log; a failure is
# recorded and the run goes on.
failed=()
part() {
    local name="$1" file="$2"; shift 2
    echo "== $name: $*" | tee -a "$out/run.log"
    local started=$SECONDS
    if "$@" >"$out/$file" 2>>"$out/run.log"; then
        echo "   ok in $((SECONDS - started)) s" | tee -a "$out/run.log"
    else
        echo "   FAILED (exit $?) in $((SECONDS - started)) s" | tee -a "$out/run.log"
        failed+=("$name")
    fi
}

# `bench load` against a real `serve --backend gpu` on loopback (port 0: the
# server prints the address it chose).
load_against_server() {
    local log="$out/serve.log" pid address=""
    "$bin" serve --backend gpu --addr 127.0.0.1:0 >"$log" 2>&1 &
    pid=$!
    for _ in $(seq 1 300); do
        address="$(sed -n 's/^listening on //p' "$log" 2>/dev/null | head -n1)"
        [ -n "$address" ] && break
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
    done
    if [ -z "$address" ]; then
        echo "serve did not start:" >&2; cat "$log" >&2
        kill "$pid" 2>/dev/null; return 1
    fi
    "$bin" bench load --server "http://$address" --json "${load_args[@]}"
    local rc=$?
    kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null
    return $rc
}

run() {
    out="$1"; shift
    local quick=0
    for a in "$@"; do
        case "$a" in
            --quick) quick=1 ;;
            *) die "unknown option $a" ;;
        esac
    done
    bin="$kit/marcopolo"
    [ -x "$bin" ] || die "no binary at $bin: run --prepare first"
    mkdir -p "$out" || die "cannot create $out"
    : >"$out/run.log"
    vulkan_env | tee -a "$out/run.log"
    local fields_args parity
    if [ "$quick" -eq 1 ]; then
        fields_args=(--sizes 64,128 --sensors 4,16 --n-theta 90 --n-rho 256 --repeats 1)
        parity="$kit/parity128.toml"
        load_args=(--sizes 64 --sensors 4 --seconds 3 --clients 2)
    else
        fields_args=(--sizes 256,512,1024 --sensors 16,64 --n-theta 360 --n-rho 1024 --repeats 3)
        parity="$kit/parity512.toml"
        load_args=(--sizes 256 --sensors 16 --seconds 30 --clients 4)
    fi
    part adapters adapters.json "$bin" bench adapters --json
    part "bench fields" bench-fields.jsonl "$bin" bench fields --backend cpu,gpu --json "${fields_args[@]}"
    part parity parity.json "$bin" bench parity "$parity" --json
    part "bench load" load.json load_against_server
    if [ "${#failed[@]}" -gt 0 ]; then
        echo "gpu-run: failed: ${failed[*]} (see $out/run.log)" >&2
        exit 1
    fi
    echo "gpu-run: every part passed; results in $out"
}

case "${1:-}" in
    --prepare) prepare ;;
    ""|-h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; [ -n "${1:-}" ] ;;
    -*) die "unknown option $1" ;;
    *) run "$@" ;;
esac
