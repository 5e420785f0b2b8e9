#!/usr/bin/env bash
# Shows that `lightseek-lab explore` catches bugs: each scripts/mutations/*.patch breaks one
# invariant's guard on purpose. In ONE scratch worktree (never the shared tree) the script
# builds and explores the unmutated code first (it must pass), then for each patch: apply,
# build, explore, `git apply -R`. A mutant is caught when explore exits non-zero with the
# patch's invariant among the failures. Logs go to $LOGS/<name>.txt.
#
#   scripts/mutations.sh [NAME...]      (default: every patch)
#   SEEDS=300 DURATION=60 WORKTREE=/tmp/mut-work CARGO_TARGET_DIR=/tmp/mut-target LOGS=/tmp/mut-logs
set -u
root=$(git rev-parse --show-toplevel)
seeds=${SEEDS:-300}
duration=${DURATION:-60}
wt=${WORKTREE:-/tmp/mut-work}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/tmp/mut-target}
logs=${LOGS:-/tmp/mut-logs}
# Faster rebuilds of one crate at a time; the mutants need no debug info.
export CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_INCREMENTAL=true
mkdir -p "$logs"

if [ ! -d "$wt" ]; then
    git -C "$root" worktree add --detach "$wt" HEAD >/dev/null || exit 2
fi
# The patches and this script from the caller's tree; the code from HEAD.
git -C "$wt" checkout --detach -q "$(git -C "$root" rev-parse HEAD)" || exit 2
git -C "$wt" reset -q --hard

names=("$@")
if [ ${#names[@]} -eq 0 ]; then
    for p in "$root"/scripts/mutations/*.patch; do names+=("$(basename "$p" .patch)"); done
fi

# The invariant a patch must break: the name's first word (limits, zero, found, counted, seeks).
invariant_of() {
    case "$1" in
        limits-*) echo limits ;;
        zero-*) echo zero-on-loss ;;
        found-*) echo found-near-lamp ;;
        counted-*) echo counted ;;
        seeks-*) echo seeks-again ;;
        *) echo "?" ;;
    esac
}

explore() { # $1: log name
    (cd "$wt" && cargo build -q --release -p lightseek-lab --bin lightseek-lab) >"$logs/$1.build.txt" 2>&1 || return 3
    "$CARGO_TARGET_DIR/release/lightseek-lab" explore --seeds "$seeds" --duration "$duration" --show 1 --shrink-runs 30 \
        >"$logs/$1.txt" 2>&1
}

explore baseline
rc=$?
echo "baseline (no mutation): explore exit $rc ($(grep -m1 'runs/s' "$logs/baseline.txt"))"
if [ $rc -ne 0 ]; then
    echo "the unmutated code fails or does not build: see $logs/baseline*.txt" >&2
    exit 2
fi

caught=0
for name in "${names[@]}"; do
    patch="$root/scripts/mutations/$name.patch"
    want=$(invariant_of "$name")
    if ! git -C "$wt" apply "$patch"; then
        echo "$name: patch does not apply"
        continue
    fi
    explore "$name"
    rc=$?
    git -C "$wt" apply -R "$patch"
    if [ $rc -eq 3 ]; then
        echo "$name: NOT BUILT (see $logs/$name.build.txt)"
        continue
    fi
    failed=$(grep -m1 -E '^[0-9]+ failed' "$logs/$name.txt" | cut -d' ' -f1)
    hits=$(grep -E "^  $want: [0-9]+ seeds" "$logs/$name.txt" | awk '{print $2}')
    if [ $rc -ne 0 ] && [ -n "$hits" ]; then
        caught=$((caught + 1))
        echo "$name: CAUGHT by $want in $hits of $seeds seeds ($failed failed in all); first: $(grep -m1 '^FAIL seed' "$logs/$name.txt")"
        grep -m1 '  rerun:' "$logs/$name.txt"
    elif [ $rc -ne 0 ]; then
        echo "$name: failed explore but not on $want (exit $rc, $failed failed): see $logs/$name.txt"
    else
        echo "$name: MISSED (explore passed $seeds seeds)"
    fi
done
echo "caught $caught of ${#names[@]} mutants"
[ "$caught" -eq "${#names[@]}" ]
