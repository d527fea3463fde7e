"""Table 1: `pantotaichi validate --json` (80 km/h baseline, paper protocol) within 20 % of
the line test for min, max, mean and std (issue 2, "Done when")."""
import json

from typer.testing import CliRunner

from pantotaichi_cli.main import app


def test_validate_json_within_20_percent():
    res = CliRunner().invoke(app, ["validate", "--json"])
    assert res.exit_code == 0, res.output
    table = json.loads(res.stdout)
    assert set(table) == {"min", "max", "mean", "std", "params"}
    params = table.pop("params")          # the effective parameter set (issue 10): line-test
    assert params["label"] == "line-test" and len(params["hash"]) == 12
    for key, row in table.items():
        assert set(row) == {"ours", "line_test", "paper", "rel_error"}
        assert row["rel_error"] == abs(row["ours"] - row["line_test"]) / row["line_test"]
        assert row["rel_error"] < 0.20, (key, row)
