"""The robust design's evidence, part by part, with its figures and tables
(``armlab delay robust``; ``armlab reproduce``'s robust-delay section).

Parts (:data:`PARTS`):

* ``growth``: the bare arm's unstable poles along the path (``growth_rates.png``);
* ``seed``: the seed loop's spectral radius and offset along the path for small mass
  errors (``seed_fragility.png``);
* ``claims``: the prototype's claims, each re-run;
* ``check``: linear analysis against simulation, a 0.02 rad step at rest;
* ``box``: the robust box for each design and realism level, through the sweep
  machinery (:mod:`armlab.batch`; resumable, parallel), summarized against the
  targets, with its (E, F) maps;
* ``tolerance``: the largest mismatch each design's linear loop tolerates (slow: ~30
  min; never a default).
"""

from __future__ import annotations

from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.batch.runner import one_thread_blas_process, run_sweep, sweep_folders
from armlab.batch.spec import sweep_from_dict
from armlab.batch.store import ResultStore
from armlab.figures import robust as figs
from armlab.diagrams.delay_config import DESIGNS, DelayConfig
from armlab.errors import ArmlabInputError
from armlab.experiments import robust_delay as rd
from armlab.io import write_result_json
from armlab.validation import positive_int

PARTS = ("growth", "seed", "claims", "check", "box", "tolerance")
DEFAULT_PARTS = ("growth", "seed", "claims", "box")
#: The box's realism levels: the box's (friction 0.5, 0.3 + saturation) and none.
REALISM = {"friction": dict(friction_viscous=rd.BOX_FRICTION[0],
                            friction_coulomb=rd.BOX_FRICTION[1], saturate=True),
           "no-friction": {}}
#: (design, switches) of the linear-vs-simulation check.
CHECK_CASES = (("seed", {}), ("seed", {"model_error": 0.01}), ("robust", {}),
               ("robust", {"model_error": 0.2}), ("robust", {"robot_model_error": 0.1}),
               ("robust", {"assumed_delay": 0.9}))


@dataclass(frozen=True)
class RobustStudyConfig:
    """What ``armlab delay robust`` runs.

    Attributes:
        parts: which of :data:`PARTS` to run.
        designs: the box's designs.
        realism: the box's realism levels (keys of :data:`REALISM`).
        fast: the box's corners only (E +-20 %, F +-10 %, D^ 0.9/1.1 D, payload 0/1 kg),
            fewer path points for ``seed``.
        interior: seeded interior points of the full box.
        seed: their seed (and the noise's).
        workers: processes for the box's runs.
    """

    parts: tuple = DEFAULT_PARTS
    designs: tuple = ("robust",)
    realism: tuple = ("friction", "no-friction")
    fast: bool = False
    interior: int = 8
    seed: int = 0
    workers: int = 2

    def __post_init__(self):
        for p in self.parts:
            if p not in PARTS:
                raise ArmlabInputError(f"unknown part {p!r}; choose from {', '.join(PARTS)}")
        for d in self.designs:
            if d not in DESIGNS:
                raise ArmlabInputError(f"unknown design {d!r}; choose from {', '.join(DESIGNS)}")
        for r in self.realism:
            if r not in REALISM:
                raise ArmlabInputError(f"unknown realism {r!r}; choose from "
                                       f"{', '.join(REALISM)}")
        positive_int("workers", self.workers)
        if isinstance(self.interior, bool) or not isinstance(self.interior, int) \
                or self.interior < 0:
            raise ArmlabInputError(f"interior points must be an integer >= 0, got "
                                   f"{self.interior!r}")


@dataclass
class RobustStudyResult:
    """Per part its rows/summary (``record``) and the files written."""

    record: dict = field(default_factory=dict)
    files: list = field(default_factory=list)

    def to_json(self) -> dict:
        return dict(self.record, files=list(self.files))


def box_sweep(design: str, realism: str, fast: bool, interior: int, seed: int):
    """The box as a sweep of the ``delay`` kind: the grid, plus the interior points."""
    params = dict(delay=1.0, noise=rd.BOX_NOISE_RAD, design=design, **REALISM[realism])
    grid = {"model_error": [-0.2, 0.2] if fast else list(rd.GRID_E),
            "robot_model_error": [-0.1, 0.1] if fast else list(rd.GRID_F),
            "assumed_delay_factor": [0.9, 1.1] if fast else list(rd.GRID_DH),
            "payload_kg": list(rd.GRID_M)}
    points = rd.box_points(0 if fast else interior, seed)[len(rd.box_points(0)):]
    scenarios = [{"params": {"model_error": e, "robot_model_error": f,
                             "assumed_delay_factor": round(dh, 2), "payload_kg": m}}
                 for e, f, dh, m in points]
    name = f"box-{design}-{realism}" + ("-fast" if fast else "")
    return sweep_from_dict({"name": name, "kind": "delay", "seed": seed, "params": params,
                            "grid": grid, "scenarios": scenarios})


def box_rows(store, sweep) -> list[dict]:
    """One row per box point (the shape :func:`robust_delay.summarize_box` reads)."""
    rows = []
    for s in sweep.scenarios:
        r = store.load(s)["result"]
        p = s.params
        rows.append({"design": p["design"], "model_error": p["model_error"],
                     "robot_model_error": p["robot_model_error"],
                     "assumed_delay_ratio": p["assumed_delay_factor"],
                     "payload_kg": p["payload_kg"], **rd.box_scores(r)})
    return rows


def run_box(config: RobustStudyConfig, out: Path, progress: bool = False,
            executor=None) -> tuple[dict, list]:
    record, files = {}, []
    for design in config.designs:
        for realism in config.realism:
            sweep = box_sweep(design, realism, config.fast, config.interior, config.seed)
            folder = out / "sweeps" / sweep.name
            report = run_sweep(sweep, folder, workers=config.workers, progress=progress,
                               reuse=sweep_folders(out / "sweeps"), executor=executor)
            rows = box_rows(ResultStore(folder), sweep)
            key = f"{design}, {realism}"
            record[key] = {"summary": rd.summarize_box(rows), "points": rows,
                           "scenarios": report.total, "errors": report.errors,
                           "command": f"armlab delay robust --parts box --designs {design} "
                                      f"--realism {realism}" + (" --fast" if config.fast
                                                                else "")}
            grid = [r for r in rows if r["model_error"] in rd.GRID_E and r["robot_model_error"]
                    in rd.GRID_F and r["assumed_delay_ratio"] in rd.GRID_DH]
            tag = f"box_{design}_{realism.replace('-', '_')}"
            files.append(figs.box_figure(grid, out, design, tag,
                                         f"{design}, {realism}: worst max|e| over D^ in "
                                         "[0.9, 1.1] D and payload 0-1 kg (rad)"))
            exact = [r for r in grid if r["assumed_delay_ratio"] == 1.0]
            if exact:
                files.append(figs.box_figure(exact, out, design, tag + "_exact_delay",
                                             f"{design}, {realism}: worst max|e| at D^ = D "
                                             "over payload (rad)"))
    return record, files


def run_robust_study(config: RobustStudyConfig, out: str | Path,
                     progress: bool = False, executor=None) -> RobustStudyResult:
    """Run the configured parts; figures and ``robust_study.json`` under ``out``
    (``progress``: a bar with an ETA for each box sweep, on stderr; ``executor``: a
    running pool for the box's sweeps, in place of ``config.workers`` new ones)."""
    out = Path(out)
    res = RobustStudyResult()
    if "growth" in config.parts:
        rows, summary = rd.growth_table(np.linspace(0, 6, 61))
        res.record["growth"] = {"summary": summary, "rows": rows}
        res.files.append(figs.growth_figure(rows, out))
    with ExitStack() as stack:
        seed = None
        if "seed" in config.parts:
            # its dense eigensolves run in a process of one BLAS thread, beside the rest
            # of the study (a single-threaded part: the box's workers share the machine)
            times = np.linspace(0, 6, 13 if config.fast else 25)
            pool = stack.enter_context(one_thread_blas_process())
            seed = pool.submit(rd.seed_table, times, (0.0, 0.01, 0.02, -0.02))
            res.record["seed"], at = None, len(res.files)
        if "claims" in config.parts:
            res.record["claims"] = rd.claims_table()
        if "check" in config.parts:
            res.record["check"] = [dict(design=d, **kw, **rd.static_check(
                3.0, DelayConfig.of(1.0, design=d, **kw))) for d, kw in CHECK_CASES]
        if "box" in config.parts:
            res.record["box"], files = run_box(config, out, progress, executor)
            res.files += files
        if seed is not None:
            rows = seed.result()
            res.record["seed"] = {"rows": rows}
            res.files.insert(at, figs.seed_figure(rows, out))
    if "tolerance" in config.parts:
        res.record["tolerance"] = rd.tolerance_table()
    res.files = [Path(f).name for f in res.files] + ["robust_study.json"]
    write_result_json(out / "robust_study.json", res.to_json())
    return res
