"""Tables 2.1-2.4 of the seed, as printed, against the model.

A printed number agrees with the model when it is the model's value correctly
rounded to the digits printed. Everything else is reported as a discrepancy, with its
kind: ``rounding`` never appears (that is agreement); ``truncated`` (within one unit of
the last printed digit, but cut rather than rounded), ``slip`` (a transcription
error), ``label`` (a row labelled with the wrong joint), ``inconsistent`` (a printed
span that is not upper - lower of the same row), ``offset`` (a DH joint offset that
the printed theta column omits). Nothing is silently fixed: the model always keeps the
manufacturer's values.
"""

from __future__ import annotations

import json
import math
from decimal import Decimal

import numpy as np

from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import JOINT_SUFFIXES, check_arm
from armlab.models.options import ModelOptions
from armlab.models.plant import arm_indices, make_arm_plant
from armlab.verification.dh import SEED_TABLES, dh_report

_JOINT_LABELS = [s.upper() for s in JOINT_SUFFIXES]


def load_seed_tables() -> dict:
    """The tables as printed; numbers kept as Decimal so their digits are known."""
    return json.loads(SEED_TABLES.read_text(), parse_float=Decimal)


def _digits(printed) -> int:
    exponent = Decimal(str(printed)).as_tuple().exponent
    return max(0, -int(exponent))


def classify(printed, model: float) -> str | None:
    """None if ``printed`` is ``model`` correctly rounded, else the discrepancy kind."""
    unit = 10.0 ** -_digits(printed)
    diff = abs(float(printed) - model)
    eps = 1e-9 * max(1.0, abs(model))
    if diff <= 0.5 * unit + eps:
        return None
    if diff <= unit + eps:
        return "truncated"
    return "slip"


def _entry(table, row, field, printed, model, kind, note=""):
    item = {"table": table, "row": row, "field": field, "seed": printed,
            "model": model, "kind": kind}
    if note:
        item["note"] = note
    return item


def compare_seed_tables(arm: str = "right", dh: dict | None = None) -> list[dict]:
    """Every discrepancy between the printed Tables 2.1-2.4 and the model."""
    check_arm(arm)
    tables = load_seed_tables()
    plant = make_arm_plant(arm, ModelOptions(spring=None))
    idx = arm_indices(plant, load_arm(arm))
    out: list[dict] = []

    # Table 2.1 against the DH parameters that reproduce the plant exactly.
    if dh is None:
        dh = dh_report(arm, samples=60)
    for row, d_model, a_model, off in zip(tables["table_2_1_dh"]["rows"], dh["dh_model_d_m"],
                                          dh["dh_model_a_m"], dh["dh_joint_offsets_rad"]):
        link = row[0]
        for field, printed, model in (("d", row[1], d_model), ("a", row[2], a_model)):
            kind = classify(printed, model)
            if kind:
                out.append(_entry("2.1", link, field, float(printed), round(model, 9), kind))
        if abs(off - float(row[4])) > 1e-12:
            out.append(_entry("2.1", link, "theta", float(row[4]), off, "offset",
                              "theta_i = q_i + offset reproduces the URDF"))

    # Table 2.2 against the URDF joint limits.
    lower = plant.GetPositionLowerLimits()[idx.position_indices]
    upper = plant.GetPositionUpperLimits()[idx.position_indices]
    for k, row in enumerate(tables["table_2_2_ranges"]["rows"]):
        label = row[0]
        lo, hi = float(lower[k]), float(upper[k])
        model = {"lower_deg": math.degrees(lo), "upper_deg": math.degrees(hi),
                 "span_deg": math.degrees(hi - lo), "lower_rad": lo, "upper_rad": hi,
                 "span_rad": hi - lo}
        for field, printed in zip(tables["table_2_2_ranges"]["columns"][1:], row[1:]):
            kind = classify(printed, model[field])
            if kind:
                out.append(_entry("2.2", label, field, float(printed),
                                  round(float(model[field]), 6), kind))
        for unit, (i_lo, i_hi, i_span) in (("deg", (1, 2, 3)), ("rad", (4, 5, 6))):
            printed_diff = float(row[i_hi]) - float(row[i_lo])
            # the printed endpoints are only known to half a unit of their last digit
            slack = 0.5 * sum(10.0 ** -_digits(row[i]) for i in (i_lo, i_hi, i_span))
            if abs(float(row[i_span]) - printed_diff) > slack + 1e-12:
                out.append(_entry("2.2", label, f"span_{unit}", float(row[i_span]),
                                  round(printed_diff, 6), "inconsistent",
                                  "printed span is not printed upper - lower"))

    # Tables 2.3 and 2.4 against the plant's bodies.
    bodies = [plant.GetBodyByName(name) for name in idx.link_names]
    for k, (row, body) in enumerate(zip(tables["table_2_3_mass_com"]["rows"], bodies)):
        if row[0] != _JOINT_LABELS[k]:
            out.append(_entry("2.3", k + 1, "label", row[0], _JOINT_LABELS[k], "label",
                              f"row {k + 1} is link {idx.link_names[k]}"))
        kind = classify(row[1], body.default_mass())
        if kind:
            out.append(_entry("2.3", k + 1, "mass_kg", float(row[1]), body.default_mass(), kind))
        for axis, printed, model in zip("xyz", row[2], body.default_com()):
            kind = classify(printed, model)
            if kind:
                out.append(_entry("2.3", k + 1, f"com_{axis}", float(printed), float(model), kind))
    columns = tables["table_2_4_inertia"]["columns"][1:]
    for row, body in zip(tables["table_2_4_inertia"]["rows"], bodies):
        # rotational inertia about the centre of mass, in the link frame
        I_cm = (body.default_spatial_inertia().Shift(body.default_com())
                .CalcRotationalInertia().CopyToFullMatrix3())
        model = {"ixx": I_cm[0, 0], "ixy": I_cm[0, 1], "ixz": I_cm[0, 2],
                 "iyy": I_cm[1, 1], "iyz": I_cm[1, 2], "izz": I_cm[2, 2]}
        for field, printed in zip(columns, row[1:]):
            kind = classify(printed, model[field])
            if kind:
                out.append(_entry("2.4", row[0], field, float(printed),
                                  float(np.round(model[field], 14)), kind))
    return out
