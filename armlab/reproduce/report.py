"""Assemble ``report.md`` from the steps' results."""

from __future__ import annotations

import time

from armlab.io import atomic_write_json, atomic_write_text
from armlab.reproduce import step_modules


def render(results, fast: bool, wall: dict) -> str:
    lines = ["# armlab reproduction report", "",
             "Every experiment of the seed (M. Bagheri, 2019) re-run with armlab's defaults, "
             "the seed's printed numbers beside ours." + (
                 " Run with `--fast`: coarser sweeps and fewer samples/generations, as each "
                 "row's command states." if fast else ""), "",
             "## Summary", "", "| step | rows | wall time (s) |", "| --- | --- | --- |"]
    for r in results:
        lines.append(f"| {r.title} | {len(r.rows)} | {wall[r.title]:.1f} |")
    for r in results:
        lines += ["", f"## {r.title}", ""]
        if r.text:
            lines += [r.text, ""]
        lines += ["| item | seed | ours | command | difference |", "| --- | --- | --- | --- | --- |"]
        for row in r.rows:
            cells = [row.item, row.seed, row.ours, f"`{row.command}`", row.note]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        for fig in r.figures:
            lines += ["", f"![{fig}]({fig})"]
    lines += ["", f"_Total wall time {sum(wall.values()):.1f} s._", ""]
    return "\n".join(lines)


def run_all(out_dir, fast: bool, only=None, progress=True):

    out_dir.mkdir(parents=True, exist_ok=True)
    results, wall = [], {}
    for mod in step_modules():
        if only and mod.__name__.rsplit(".", 1)[-1] not in only:
            continue
        if progress:
            import sys

            print(f"armlab reproduce: {mod.TITLE} ...", file=sys.stderr, flush=True)
        start = time.perf_counter()
        res = mod.run(out_dir, fast)
        wall[res.title] = time.perf_counter() - start
        atomic_write_json(out_dir / f"{mod.__name__.rsplit('.', 1)[-1]}.json",
                          {"title": res.title, "rows": [r.as_dict() for r in res.rows],
                           "data": res.data})
        results.append(res)
    atomic_write_text(out_dir / "report.md", render(results, fast, wall))
    return results, wall
