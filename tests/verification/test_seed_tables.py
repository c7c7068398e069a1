"""Tables 2.1-2.4 as printed vs the model: every discrepancy is found and reported."""

from decimal import Decimal

import pytest

from armlab.verification.seed_tables import classify, compare_seed_tables

# The complete list the comparison must find, no more and no fewer. A new entry
# means the model changed (or the comparison broke); a missing one, the same.
EXPECTED = {
    ("2.1", 2, "theta", "offset"),
    ("2.2", "S0", "lower_deg", "slip"), ("2.2", "S0", "upper_deg", "slip"),
    ("2.2", "S0", "lower_rad", "truncated"), ("2.2", "S0", "upper_rad", "truncated"),
    ("2.2", "S0", "span_rad", "truncated"), ("2.2", "S0", "span_deg", "inconsistent"),
    ("2.2", "E0", "lower_deg", "slip"), ("2.2", "E0", "upper_deg", "slip"),
    ("2.2", "E0", "span_deg", "slip"), ("2.2", "E0", "span_deg", "inconsistent"),
    ("2.2", "E0", "lower_rad", "truncated"), ("2.2", "E0", "upper_rad", "truncated"),
    ("2.2", "E0", "span_rad", "truncated"),
    ("2.2", "E1", "lower_deg", "truncated"),
    ("2.2", "W0", "lower_deg", "slip"), ("2.2", "W0", "upper_deg", "slip"),
    ("2.2", "W0", "span_rad", "truncated"),
    ("2.2", "W1", "span_rad", "truncated"),
    ("2.2", "W2", "lower_deg", "slip"), ("2.2", "W2", "upper_deg", "slip"),
    ("2.2", "W2", "span_rad", "truncated"),
    ("2.3", 2, "label", "label"), ("2.3", 3, "label", "label"), ("2.3", 4, "label", "label"),
    ("2.4", "Upper Elbow", "iyy", "slip"),
}


@pytest.mark.parametrize("arm", ["right", "left"])
def test_discrepancies_are_exactly_the_known_ones(arm):
    found = compare_seed_tables(arm)
    keys = {(d["table"], d["row"], d["field"], d["kind"]) for d in found}
    assert len(keys) == len(found)
    assert keys == EXPECTED


def test_upper_elbow_iyy_slip_is_a_dropped_digit():
    (slip,) = [d for d in compare_seed_tables("right") if d["field"] == "iyy"]
    assert slip["seed"] == 0.0284435207 and slip["model"] == 0.02844355207


@pytest.mark.parametrize("printed,model,kind", [
    ("0.3644", 0.36442, None),          # correct rounding
    ("0.2295", 0.229525, None),
    ("1.7016", 1.70167993878, "truncated"),
    ("97.494", 97.4990, "slip"),
    ("0.0284435207", 0.02844355207, "slip"),
    ("-123", -123.0141, None),
    ("153", 152.865, None),
])
def test_classify(printed, model, kind):
    assert classify(Decimal(printed), model) == kind
