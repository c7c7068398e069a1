"""armlab reproduce: report.md with the seed's numbers beside ours."""

import json

from armlab.cli import main


def test_foundation_step_writes_its_folder_and_a_rerun_reuses_it(tmp_path, capsys):
    out = tmp_path / "rep"
    code = main(["reproduce", "--fast", "--only", "foundation", "--out", str(out), "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["fast"] is True and summary["ran"] == 1
    report = (out / "report.md").read_text()
    assert "| Table 2.1 DH parameters |" in report and "(foundation/workspace.png)" in report
    data = json.loads((out / "foundation" / "foundation.json").read_text())
    assert len(data["data"]["verify"]["seed_table_discrepancies"]) == 26
    assert (out / "foundation" / "workspace.png").exists()
    assert json.loads((out / "foundation" / "manifest.json").read_text())["finished"] is True
    code = main(["reproduce", "--fast", "--only", "foundation", "--out", str(out), "--json"])
    again = json.loads(capsys.readouterr().out)
    assert code == 0 and (again["ran"], again["reused"]) == (0, 1)
    assert (out / "report.md").read_text() == report.replace(
        "| ran |", "| reused (manifest matches) |")


def test_unknown_step_is_exit_2(tmp_path, capsys):
    code = main(["reproduce", "--only", "everything", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and "'everything'" in err
    assert not (tmp_path / "r").exists()
