#!/usr/bin/env bash
# Regenerates the committed reports with S = 32 realisations per statement (issue 18: "the
# committed report (docs/report, docs/report-paper) uses S = 32"), both frame orientations'
# claim summaries of docs/fidelity.md, and checks the page's numbers against them.
# Run from the repository root, after every other change of the code has landed:
#
#     nice bash examples/regenerate_reports.sh            # ≈ 4 full reproduce runs
#
# Each `reproduce` writes OUT/report.md, OUT/summary.json and the figures; its --json goes to
# OUT/reproduce.json (uncommitted: large) and examples/fidelity_summary.py condenses it into the
# small docs/fidelity/*.json that docs/fidelity.md cites.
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

# the small summaries docs/fidelity.md cites (then update the page's numbers from them)
$PY examples/fidelity_summary.py "$TMP" --out docs/fidelity
