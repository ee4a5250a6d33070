#!/usr/bin/env bash
# The same `glshade bench` command on an earlier commit and on this tree, alternating, in
# one run: the side-by-side figures the README quotes for "no measurable slowdown".
#
#   benchmarks/against_commit.sh REV ROUNDS OUT -- BENCH-ARGS...
#   e.g. benchmarks/against_commit.sh 5ddb75a 2 /tmp/side -- --only lights,setup --rounds 5
#
# REV is checked out into OUT/base (a git worktree) and run with this tree's .venv python
# and PYTHONPATH pointing at it (its shaders linked as glshade/glsl where needed, below). Each round runs base then this tree; the JSON of
# each run lands in OUT/<tree>-<round>/, and a summary of the setup rows and the
# frame-time ratios is printed at the end (benchmarks/side_by_side.py).
set -euo pipefail
cd "$(dirname "$0")/.."
rev=$1 rounds=$2 out=$3
shift 3
[ "${1:-}" = "--" ] && shift
mkdir -p "$out"
if [ ! -d "$out/base" ]; then
    git worktree add -q --detach "$out/base" "$rev"
fi
# a commit whose shaders are the package glshade.glsl only through the installed mapping
# (shaders/ beside glshade/): link them where its own glshade finds them, so that REV's
# Python does not run this tree's shaders
if [ -f "$out/base/shaders/__init__.py" ] && [ ! -e "$out/base/glshade/glsl" ]; then
    ln -s ../shaders "$out/base/glshade/glsl"
fi
py=$PWD/.venv/bin/python
for r in $(seq 1 "$rounds"); do
    for tree in base head; do
        dir=$out/$tree-$r
        rm -rf "$dir"
        if [ "$tree" = base ]; then
            (cd "$out/base" && PYTHONPATH="$out/base" "$py" -m glshade bench "$@" \
                --no-plots --no-progress -o "$dir")
        else
            "$py" -m glshade bench "$@" --no-plots --no-progress -o "$dir"
        fi
    done
done
"$py" benchmarks/side_by_side.py "$out"
