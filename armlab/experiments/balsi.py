"""Chapter 4: BaLSI adaptive control of the two-link arm and its baselines (no
identifier, Slotine-Li), for the seed's regulation (Sec. 4.3) and tracking (Sec. 4.4)
cases."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armlab.diagrams.balsi import IDENTIFIERS, check_identifier
from armlab.diagrams.balsi_cases import BalsiCase, lumped_from_seed, make_case
from armlab.figures.balsi import comparison_figures, run_figures
from armlab.experiments.balsi_run import BalsiRun, run_case
from armlab.figures.replay import write_replay_html
from armlab.errors import ArmlabInputError
from armlab.io import atomic_save_npz, finite_or_none, write_result_json
from armlab.models.two_link import TWO_LINK_URDF
from armlab.validation import as_vector


#: Longest run, s: ten times the seed's 20 s horizon (Sec. 4.3-4.4), room for slow
#: settling while a slip such as ``--duration 1e6`` (days of wall time) is refused.
MAX_DURATION_S = 200.0


@dataclass(frozen=True)
class BalsiConfig:
    """One BaLSI experiment on the two-link arm (4.42)-(4.46); ``None`` keeps the
    case's default (:func:`armlab.diagrams.balsi_cases.make_case`).

    Attributes:
        case: ``"regulation"`` (to the upright q = (-pi/2, 0) rad) or ``"tracking"``.
        identifiers: which of ``"balsi"``, ``"none"``, ``"slotine-li"`` to run.
        duration: simulated time, s (default 20; at most :data:`MAX_DURATION_S`).
        period: T of (4.8), the longest time between events, s (default 5).
        V: the Lyapunov function of the trigger (4.10): two weights (of |e1|^2 in
            rad^2, |e2|^2 in (rad/s)^2) or the 16 entries of P in E^T P E.
        a: the decay allowance a(x) of (4.10), in the same two forms.
        theta0: initial estimate [a1, a2, a3, a4], kg m^2 (default: the seed's, mapped
            from (4.50)).
        theta0_seed: initial estimate in the seed's coordinates (4.47)-(4.50),
            instead.
        lower: lower corner of the box Theta, kg m^2.
        upper: upper corner of the box Theta, kg m^2.
        law: ``"auto"`` ((4.20) when feasible, else (4.22)), ``"relaxed"`` ((4.22))
            or ``"exact"`` ((4.20)).
        gamma: weight of the residual in (4.22) (default 1e6).
        alpha: backstepping gain of (4.26)-(4.41), 1/s (default 1).
        beta: backstepping gain of (4.26)-(4.41), 1/s (default 1).

    Raises:
        ArmlabInputError: an unknown case, identifier or law, T <= 0, a V or a that is
            not positive definite, theta0 outside Theta, wrong lengths.
    """

    case: str = "regulation"
    identifiers: tuple = ("balsi",)
    duration: float | None = None
    period: float | None = None
    V: tuple | None = None
    a: tuple | None = None
    theta0: tuple | None = None
    theta0_seed: tuple | None = None
    lower: tuple | None = None
    upper: tuple | None = None
    law: str | None = None
    gamma: float | None = None
    alpha: float | None = None
    beta: float | None = None

    def __post_init__(self):
        if isinstance(self.duration, (int, float)) and self.duration > MAX_DURATION_S:
            raise ArmlabInputError(
                f"duration {self.duration!r} s is longer than {MAX_DURATION_S:g} s, ten "
                "times the seed's 20 s runs of Sec. 4.3-4.4")
        for ident in self.identifiers:
            check_identifier(ident)
        if not self.identifiers:
            raise ArmlabInputError("no identifier selected")
        self.balsi_case()  # every check of the case now

    def balsi_case(self) -> BalsiCase:
        """The validated :class:`~armlab.diagrams.balsi_cases.BalsiCase` of this config."""
        theta0 = self.theta0
        if self.theta0_seed is not None:
            if theta0 is not None:
                raise ArmlabInputError("give --theta0 or --theta0-seed, not both")
            theta0 = lumped_from_seed(as_vector("--theta0-seed", self.theta0_seed, 4))
        if theta0 is not None:
            as_vector("theta0", theta0, 4)

        def tup(v):
            return None if v is None else tuple(float(x) for x in v)

        return make_case(self.case, duration=self.duration, period=self.period, V=tup(self.V),
                         a=tup(self.a), theta0=tup(theta0), lower=tup(self.lower),
                         upper=tup(self.upper), law=self.law, gamma=self.gamma,
                         alpha=self.alpha, beta=self.beta)


@dataclass
class BalsiResult:
    """One run per identifier of one case.

    Attributes:
        case: the case that ran (:class:`~armlab.diagrams.balsi_cases.BalsiCase`).
        runs: :class:`~armlab.experiments.balsi_run.BalsiRun` by identifier (summary,
            trajectories with t in s, q in rad, torques in N m, estimates in kg m^2,
            the events).
    """

    case: BalsiCase
    runs: dict

    def summary(self, identifier: str) -> dict:
        """The JSON summary of one identifier's run (events listed)."""
        run = self.runs[identifier]
        s = dict(run.summary)
        s["events"] = [ev.as_dict() for ev in run.events]
        s["settings"] = self.case.describe()
        return finite_or_none(s)

    def to_json(self) -> dict:
        """One run: its summary without the event list; several: ``runs`` by name."""
        if len(self.runs) == 1:
            s = self.summary(next(iter(self.runs)))
            s.pop("events")
            return s
        return {"case": self.case.name, "identifier": "all",
                "runs": {k: {kk: vv for kk, vv in self.summary(k).items() if kk != "events"}
                         for k in self.runs}}

    def write_replay(self, path: str | Path) -> list:
        """HTML replays of the two-link arm (the reference as a ghost): ``path`` for one
        run; ``<stem>_<identifier>.html`` beside it for several."""

        path = Path(path)
        out = []
        for ident, run in self.runs.items():
            target = path if len(self.runs) == 1 else path.with_name(
                f"{path.stem}_{ident}{path.suffix}")
            k = int(np.argmin(np.all(np.isfinite(run.state), axis=1))) \
                if not np.all(np.isfinite(run.state)) else len(run.t)
            out.append(write_replay_html(target, run.t[:k], run.state[:k, :2],
                                         q_des=run.desired[:k, :2],
                                         urdf_text=TWO_LINK_URDF.read_text(),
                                         title=f"armlab balsi run: {self.case.name}, "
                                               f"{ident}"))
        return out

    def write(self, out: str | Path, figures: bool = True) -> list[str]:
        """Per run ``balsi_<case>_<identifier>.json`` and ``.npz`` (and figures); with
        several runs, the comparison figures."""

        out = Path(out)
        written = []
        for ident, run in self.runs.items():
            stem = f"balsi_{self.case.name}_{ident}"
            files = [p.name for p in run_figures(run, out, stem)] if figures else []
            s = self.summary(ident)
            s["files"] = files + [f"{stem}.npz", f"{stem}.json"]
            run.summary["files"] = s["files"]
            atomic_save_npz(out / f"{stem}.npz", t=run.t, state=run.state, desired=run.desired,
                            torque=run.torque, theta_hat=run.theta_hat, V=run.V)
            write_result_json(out / f"{stem}.json", s)
            written += s["files"]
        if figures:
            label = "all" if len(self.runs) > 1 else next(iter(self.runs))
            written += [p.name for p in comparison_figures(self.runs, out,
                                                           f"balsi_{self.case.name}_{label}")]
        return written


def run_balsi(config: BalsiConfig = BalsiConfig()) -> BalsiResult:
    """Simulate the case once per identifier: the backstepping controller (4.41) with
    BaLSI's event-triggered estimate ((4.8)-(4.10), (4.20)/(4.22)), with none, or with
    the Slotine-Li adaptive law."""
    case = config.balsi_case()
    runs: dict[str, BalsiRun] = {ident: run_case(case, ident) for ident in config.identifiers}
    return BalsiResult(case, runs)


__all__ = ["BalsiConfig", "BalsiResult", "IDENTIFIERS", "run_balsi"]
