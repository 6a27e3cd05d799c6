#!/usr/bin/env bash
# Regenerates every sample recording of this folder with the emulator (fast mode, fixed seeds).
# Run from the repository root: bash recordings/make.sh   (about 3 minutes)
set -euo pipefail
LGP30=${LGP30:-.venv/bin/lgp30}
cd "$(dirname "$0")/.."
record() {  # record NAME SCENARIO
  "$LGP30" run --scenario "$2" --record "recordings/$1.mcap" --force --no-decoded --json > "recordings/$1.json"
}
for s in 26kn-0pct-12kmh 26kn-5pct-12kmh 26kn-10pct-12kmh 26kn-15pct-12kmh \
         26kn-15pct-6kmh 26kn-15pct-10kmh 34.5kn-15pct-12kmh; do
  record "$s" "$s"
done
for s in 34.5kn-0pct-12kmh 34.5kn-5pct-12kmh 34.5kn-10pct-12kmh; do
  record "$s-150s" "recordings/scenarios/$s-150s.toml"
done
"${LGP30%/lgp30}/python" recordings/index.py
