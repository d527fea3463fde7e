#!/usr/bin/env bash
# Regenerates the committed reports with S = 32 realisations per statement (issue 18: "the
# committed report (docs/report, docs/report-paper) uses S = 32") and the claim summaries of
# docs/fidelity.md (both frame orientations of line-test, paper and the deterministic line).
# Run from the repository root, after every other change of the code has landed:
#
#     nice bash examples/regenerate_reports.sh     # 6 reproduce runs; at S = 16 each took 125–135 s of CPU
#     # at S = 32 (2026-12-17, 2-core machine, load 5–9): 97–116 s of wall each with the knee leading,
#     # 349–405 s with it trailing (wall_s of each run, docs/fidelity.md)
#
# The two reports write OUT/report.md, OUT/summary.json and the figures; every run's --json goes
# to $TMP/NAME.json (uncommitted: large) and examples/fidelity_summary.py condenses them into the
# small docs/fidelity/*.json that docs/fidelity.md cites (then update the page's numbers).
set -euo pipefail
PT=${PT:-pantotaichi}
PY=${PY:-python}
SEEDS=${SEEDS:-32}
TMP=${TMP:-recordings/fidelity}
mkdir -p "$TMP"

# the committed reports (default orientation: the knee leads)
$PT reproduce --seeds "$SEEDS" --out docs/report --json > "$TMP/line-test-lead.json"
$PT reproduce --seeds "$SEEDS" --params paper --out docs/report-paper --json > "$TMP/paper-lead.json"

# the mirrored frame (the knee trails), claims only
$PT reproduce --seeds "$SEEDS" --params docs/fidelity/knee-trailing.toml --no-figures --no-budget \
    --out "$TMP/line-test-trail" --json > "$TMP/line-test-trail.json"
$PT reproduce --seeds "$SEEDS" --params docs/fidelity/paper-knee-trailing.toml --no-figures --no-budget \
    --out "$TMP/paper-trail" --json > "$TMP/paper-trail.json"

# the deterministic-baseline line (docs/calibration/deterministic/, issue 18 item 5), both orientations
$PT reproduce --seeds "$SEEDS" --params docs/calibration/deterministic/calibrated.toml --no-figures --no-budget \
    --out "$TMP/deterministic-lead" --json > "$TMP/deterministic-lead.json"
$PT reproduce --seeds "$SEEDS" --params docs/fidelity/deterministic-knee-trailing.toml --no-figures --no-budget \
    --out "$TMP/deterministic-trail" --json > "$TMP/deterministic-trail.json"

# the small summaries docs/fidelity.md cites (then update the page's numbers from them)
$PY examples/fidelity_summary.py "$TMP" --out docs/fidelity
