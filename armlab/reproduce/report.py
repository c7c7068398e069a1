"""Render ``report.md`` and each step's ``section.md`` from the steps' results."""

from __future__ import annotations

#: what the summary says of a step, by the runner's status
STATUS_TEXT = {"ran": "ran", "reused": "reused (manifest matches)",
               "over-budget": "not run: over the --budget (a rerun continues)",
               "not-selected": "not run (--only)", "pending": "not run yet"}


def result_record(name: str, res) -> dict:
    """A :class:`~armlab.reproduce.StepResult` as the JSON ``<step>/<step>.json`` holds."""
    return {"step": name, "title": res.title, "rows": [r.as_dict() for r in res.rows],
            "figures": list(res.figures), "text": res.text, "data": res.data}


def render_section(record: dict, prefix: str = "") -> list[str]:
    """One step's section: its text, its table of rows and its figures.

    Args:
        record: the step's :func:`result_record`.
        prefix: folder of the step's files relative to the markdown file ("" in the
            step's own ``section.md``, ``"<step>/"`` in ``report.md``).
    """
    lines = [f"## {record['title']}", ""]
    if record["text"]:
        lines += [record["text"], ""]
    lines += ["| item | seed | ours | command | difference |", "| --- | --- | --- | --- | --- |"]
    for row in record["rows"]:
        cells = [row["item"], row["seed"], row["ours"], f"`{row['command']}`", row["note"]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    for fig in record["figures"]:
        lines += ["", f"![{fig}]({prefix}{fig})"]
    return lines + [""]


def render(entries: list[dict], fast: bool) -> str:
    """``report.md``: a summary of every step, then the section of each finished one.

    Args:
        entries: per step, in report order: ``name``, ``title``, ``status`` (a key of
            :data:`STATUS_TEXT`), ``wall_s`` (of the run that made its results, or
            None) and ``record`` (its :func:`result_record`, or None when not finished).
    """
    lines = ["# armlab reproduction report", "",
             "Every experiment of the seed (M. Bagheri, 2019) re-run with armlab's defaults, "
             "the seed's printed numbers beside ours." + (
                 " Run with `--fast`: coarser sweeps and fewer samples/generations, as each "
                 "row's command states." if fast else ""), "",
             "## Summary", "", "| step | rows | wall time (s) | this run |",
             "| --- | --- | --- | --- |"]
    for e in entries:
        rows = len(e["record"]["rows"]) if e["record"] else "-"
        wall = f"{e['wall_s']:.1f}" if e["record"] and e["wall_s"] is not None else "-"
        lines.append(f"| {e['title']} | {rows} | {wall} | {STATUS_TEXT[e['status']]} |")
    done = [e for e in entries if e["record"]]
    missing = len(entries) - len(done)
    if missing:
        lines += ["", f"_{missing} of {len(entries)} steps not in this report; "
                      "`armlab reproduce` with the same options runs them._"]
    for e in done:
        lines += [""] + render_section(e["record"], f"{e['name']}/")
    total = sum(e["wall_s"] or 0.0 for e in done)
    lines += [f"_Total wall time of the steps shown {total:.1f} s._", ""]
    return "\n".join(lines)
