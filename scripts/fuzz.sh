#!/usr/bin/env bash
# Coverage-guided fuzzing (cargo-fuzz / libFuzzer) of every reader of user input:
# the four point-cloud formats, URDF, scene TOML and hand TOML; the stdin of fk, ik
# and motion (target stdin), and the demo scene's [options] table through grasps
# (target scene_options).
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]     # default 60 s per target, all targets
#
# Needs `cargo install cargo-fuzz`. This machine has only stable rustc, so the
# nightly flags cargo-fuzz passes are unlocked with RUSTC_BOOTSTRAP=1 (set here).
# Sanitizer: FUZZ_SANITIZER=address (default) or none (faster, catches panics,
# aborts, timeouts and OOMs but not memory errors; the crate is unsafe-free).
# Seeds are copied from the real files (../shared/data, assets/, tests/fixtures)
# into fuzz/corpus/<target>/ (git-ignored); crashes land in fuzz/artifacts/<target>/.
# FUZZ_JOBS=N forks N workers; FUZZ_KEEP_GOING=1 records crashes and goes on;
# FUZZ_SEED=N fixes libFuzzer's random seed.
# Known crashes, minimized, are kept in fuzz/regressions/<target>/.
# CI (scripts/test.sh) runs it for 60 s per target without a sanitizer.
set -euo pipefail

cd "$(dirname "$0")/.."
ROOT=$PWD
SECONDS_PER_TARGET=${1:-60}
shift || true
ALL_TARGETS=(cloud_ply cloud_pcd cloud_npy cloud_mcap urdf scene hand stdin scene_options)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL_TARGETS[@]}")
SANITIZER=${FUZZ_SANITIZER:-address}
JOBS=${FUZZ_JOBS:-1}
SHARED=${GOALGRASP_SHARED_DATA:-$ROOT/../shared/data}

export RUSTC_BOOTSTRAP=1

seed() { # seed TARGET FILE... (missing files are skipped)
    local dir="$ROOT/fuzz/corpus/$1"
    shift
    mkdir -p "$dir"
    for f in "$@"; do
        [ -f "$f" ] && cp -n "$f" "$dir/seed-$(basename "$f")" || true
    done
}

seed cloud_ply "$ROOT"/tests/fixtures/clouds/*.ply
seed cloud_pcd "$ROOT"/tests/fixtures/clouds/*.pcd "$SHARED"/clouds/pcd/milk_color.pcd
seed cloud_npy "$ROOT"/tests/fixtures/clouds/*.npy
seed cloud_mcap "$ROOT"/tests/fixtures/clouds/*.mcap "$SHARED"/clouds/mcap/milk_*.mcap
seed urdf "$ROOT"/assets/robots/*.urdf "$SHARED"/robots/example-robot-data/robots/*/urdf/*.urdf
seed scene "$ROOT"/assets/scenes/*.toml
seed hand "$ROOT"/assets/hands/*.toml
# Small hand-written seeds for the text formats' other encodings.
seed cloud_ply "$ROOT"/fuzz/seeds/cloud_ply/*
seed cloud_pcd "$ROOT"/fuzz/seeds/cloud_pcd/*
seed cloud_npy "$ROOT"/fuzz/seeds/cloud_npy/*
# Issue 20's entry points: scene options at the bounds of goalgrasp::limits, a
# URDF nested 4000 deep (past the depth limit) with a mimic joint.
seed scene "$ROOT"/fuzz/seeds/scene/*
seed urdf "$ROOT"/fuzz/seeds/urdf/*
# stdin of fk (first byte 0), ik (1) and motion (2); the [options] table of the demo scene.
seed stdin "$ROOT"/fuzz/seeds/stdin/*
seed scene_options "$ROOT"/fuzz/seeds/scene_options/* "$ROOT"/fuzz/regressions/scene_options/*

cd "$ROOT/fuzz"
# the binaries are looked up below in fuzz/target, whatever CARGO_TARGET_DIR says
export CARGO_TARGET_DIR="$ROOT/fuzz/target"
# Build every target once, then run the binaries directly, so that each target
# gets its SECONDS of fuzzing (not a rebuild when the sources changed meanwhile).
if ! cargo fuzz build --sanitizer "$SANITIZER" >"$ROOT/fuzz/last-build.log" 2>&1; then
    echo "!! cargo fuzz build failed:" >&2
    tail -n 30 "$ROOT/fuzz/last-build.log" >&2
    exit 1
fi
grep -E '^(warning: unused)|Finished' "$ROOT/fuzz/last-build.log" || true
BIN="$ROOT/fuzz/target/$(rustc -vV | sed -n 's/^host: //p')/release"
status=0
fork_flags=""
# FUZZ_SEED=N: libFuzzer's own random seed, so a run repeats (CI sets it)
seed_flag=""
[ -n "${FUZZ_SEED:-}" ] && seed_flag="-seed=$FUZZ_SEED"
[ "$JOBS" -gt 1 ] && fork_flags="-fork=$JOBS"
# FUZZ_KEEP_GOING=1: fork mode that records a crash and goes on (past a known one).
[ "${FUZZ_KEEP_GOING:-0}" = 1 ] && fork_flags="-fork=$JOBS -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1"
for t in "${TARGETS[@]}"; do
    case $t in
        cloud_*) max_len=262144 ;;
        *) max_len=65536 ;;
    esac
    # scene_options runs the grasp stage, whose worst accepted input (the IK-work
    # bound, about 4 s in a release build) takes up to ~3 times that in this
    # instrumented one: its limit is the issue's 30 s, not the readers' 10 s.
    case "$t" in
        scene_options) timeout=30 ;;
        *) timeout=10 ;;
    esac
    mkdir -p "$ROOT/fuzz/artifacts/$t"
    echo "== $t: ${SECONDS_PER_TARGET}s (sanitizer $SANITIZER)"
    start=$(date +%s)
    if ! "$BIN/$t" "$ROOT/fuzz/corpus/$t" \
        -artifact_prefix="$ROOT/fuzz/artifacts/$t/" \
        -max_total_time="$SECONDS_PER_TARGET" -rss_limit_mb=2048 -timeout="$timeout" \
        -max_len="$max_len" $fork_flags $seed_flag -print_final_stats=1 \
        >"$ROOT/fuzz/last-$t.log" 2>&1; then
        echo "!! $t: crash, see fuzz/artifacts/$t/ and fuzz/last-$t.log"
        grep -E '^(==[0-9]+==|SUMMARY|artifact_prefix|Test unit written|thread .* panicked)' "$ROOT/fuzz/last-$t.log" | head -n 8
        status=1
    fi
    grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb)' "$ROOT/fuzz/last-$t.log" || true
    echo "== $t: ran $(( $(date +%s) - start ))s, corpus $(ls "$ROOT/fuzz/corpus/$t" | wc -l) inputs"
done
exit $status
