#!/usr/bin/env bash
# Flash budget of the no_std build (docs/flight-computer.md, "Size and time budget"): builds the proof crate
# (release, panic = abort, three exported f32 models of 50 points), links its compensated
# control step into a host executable with --gc-sections (only what that step reaches is
# kept), and prints `size` of it against an empty program linked the same way: the
# difference of .text and .rodata is what the compensator, the autopilot and the
# allocator add. Host target (x86-64 here); for a Cortex-M see docs/flight-computer.md.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --quiet
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'int main(void) { return 0; }\n' >"$tmp/empty.c"
cc -O2 -Wl,--gc-sections size_probe.c target/release/libuam_no_std_check.a -lm -o "$tmp/probe"
cc -O2 -Wl,--gc-sections "$tmp/empty.c" -o "$tmp/empty"
section() { size -A "$1" | awk -v s="$2" '$1 == s { print $2 }'; }
for s in .text .rodata; do
    p=$(section "$tmp/probe" "$s"); e=$(section "$tmp/empty" "$s"); e=${e:-0}
    echo "$s probe $p empty $e added $((p - e))"
done
