# Sourced by the benchmark scripts, from the repository's root: `setup`, `machine` and
# `adapter` start them; `median RUNS COMMAND…` prints the median wall time of RUNS runs of
# COMMAND (output discarded), in seconds.

# The build measured, `$sdfc`: `$SDFC` if set, else this checkout's release build (built
# first); and a scratch folder `$tmp`, removed on exit.
setup() {
    if [[ -z "${SDFC:-}" ]]; then
        cargo build --release -q -p sdfc-cli
    fi
    sdfc=${SDFC:-target/release/sdfc}
    tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
}

# The table's first line: the machine and the date.
machine() {
    echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); $(date -u +%Y-%m-%d)"
}

# The GPU adapter wgpu finds, as `sdfc render --stats` names it.
adapter() {
    echo "GPU adapter: $("$sdfc" render examples/snowman.sdf -o "$tmp/a.png" --width 8 --height 8 --backend gpu --stats 2>&1 | sed -n "s/^adapter: *//p" | head -1)"
}
median() {
    local runs=$1
    shift
    local times=()
    for _ in $(seq "$runs"); do
        local s e
        s=$(date +%s.%N)
        "$@" >/dev/null 2>&1
        e=$(date +%s.%N)
        times+=("$(echo "$e - $s" | bc)")
    done
    printf '%s\n' "${times[@]}" | sort -n | sed -n "$(( (runs + 1) / 2 ))p"
}

# `pair RUNS COMMAND…`, with `@sdfc@` in COMMAND standing for the binary: COMMAND timed with the
# baseline `$BASE` and with `$sdfc` one after the other, twice over, each the median of RUNS;
# prints `before → now`, the smaller of each build's two medians, so that a burst of load on
# the machine falls on both builds or on neither figure.
pair() {
    local runs=$1
    shift
    local b=() n=()
    for _ in 1 2; do
        b+=("$(median "$runs" "${@/@sdfc@/$BASE}")")
        n+=("$(median "$runs" "${@/@sdfc@/$sdfc}")")
    done
    printf '%.2f → %.2f' "$(printf '%s\n' "${b[@]}" | sort -n | head -1)" "$(printf '%s\n' "${n[@]}" | sort -n | head -1)"
}

# `measure RUNS COMMAND…`, with `@sdfc@` in COMMAND standing for the binary: `pair` where a
# baseline `$BASE` is set, else the median of RUNS with `$sdfc`; to two decimals either way.
measure() {
    if [[ -n "${BASE:-}" ]]; then
        pair "$@"
    else
        local runs=$1
        shift
        printf '%.2f' "$(median "$runs" "${@/@sdfc@/$sdfc}")"
    fi
}

# The builds measured: the baseline (if any), then this one.
builds() {
    if [[ -n "${BASE:-}" ]]; then
        echo "$BASE"
    fi
    echo "$sdfc"
}
