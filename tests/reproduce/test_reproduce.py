"""armlab reproduce: report.md with the seed's numbers beside ours."""

import json

from armlab.cli import main


def test_foundation_step_writes_report(tmp_path, capsys):
    out = tmp_path / "rep"
    code = main(["reproduce", "--fast", "--only", "foundation", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["fast"] is True
    report = (out / "report.md").read_text()
    assert "| Table 2.1 DH parameters |" in report and "workspace.png" in report
    data = json.loads((out / "foundation.json").read_text())
    assert len(data["data"]["verify"]["seed_table_discrepancies"]) == 26
    assert (out / "workspace.png").exists()


def test_unknown_step_is_exit_2(tmp_path, capsys):
    code = main(["reproduce", "--only", "everything", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and "'everything'" in err
    assert not (tmp_path / "r").exists()
