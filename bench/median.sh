# Sourced by the benchmark scripts: `median RUNS COMMAND…` prints the median wall time of RUNS
# runs of COMMAND (output discarded), in seconds.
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
