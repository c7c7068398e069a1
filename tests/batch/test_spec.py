"""Sweep spec files: expansion, ids, and one-line errors naming the bad key."""

import pytest

from armlab.batch.spec import load_sweep, sweep_from_dict
from armlab.errors import ArmlabInputError


def test_grid_expands_as_cartesian_product_in_order():
    sweep = sweep_from_dict({"kind": "workspace", "seed": 3, "params": {"samples": 10},
                             "grid": {"resolution": [0.1, 0.2], "seed": [0, 1]}})
    got = [(s.params["resolution"], s.seed) for s in sweep.scenarios]
    assert got == [(0.1, 0), (0.1, 1), (0.2, 0), (0.2, 1)]
    assert all(s.params["samples"] == 10 for s in sweep.scenarios)


def test_ids_depend_on_content_only():
    a = sweep_from_dict({"kind": "workspace", "grid": {"samples": [5, 6]}})
    b = sweep_from_dict({"kind": "workspace", "scenarios": [{"params": {"samples": 6}},
                                                             {"params": {"samples": 5}}]})
    assert {s.id for s in a.scenarios} == {s.id for s in b.scenarios}
    assert len({s.id for s in a.scenarios}) == 2


def test_defaults_are_filled_in():
    (s,) = sweep_from_dict({"kind": "workspace", "scenarios": [{}]}).scenarios
    assert s.params == {"samples": 100_000, "resolution": 0.05} and s.seed == 0


BAD = [
    ({"kind": "workspace", "grid": {"samples": [1]}, "colour": 1}, "'colour'"),
    ({"kind": "nope", "grid": {"samples": [1]}}, "'nope'"),
    ({"kind": "workspace", "grid": {"sample": [1]}}, "'sample'"),
    ({"kind": "workspace", "grid": {"samples": []}}, "grid.samples is empty"),
    ({"kind": "workspace", "grid": {"samples": 5}}, "grid.samples must be a list"),
    ({"kind": "workspace", "grid": {}}, "non-empty"),
    ({"kind": "workspace", "grid": {"samples": ["many"]}}, "'many'"),
    ({"kind": "workspace", "grid": {"samples": [0]}}, "grid.samples must be >= 1"),
    ({"kind": "workspace", "grid": {"samples": [True]}}, "True"),
    ({"kind": "workspace", "grid": {"resolution": [-0.1]}}, "-0.1"),
    ({"kind": "workspace", "seed": -1, "grid": {"samples": [1]}}, "seed must be an integer"),
    ({"kind": "workspace", "grid": {"seed": [1.5]}}, "1.5"),
    ({"kind": "workspace"}, "no scenarios"),
    ({"grid": {"samples": [1]}}, "needs a top-level kind"),
    ({"kind": "workspace", "scenarios": [{"param": {}}]}, "'param'"),
    ({"kind": "workspace", "scenarios": [{}, {}]}, "listed twice"),
    ({"kind": "workspace", "params": [1, 2], "grid": {"samples": [1]}}, "params must be a table"),
    ([1, 2], "table of keys"),
]


@pytest.mark.parametrize("data,named", BAD, ids=[n for _, n in BAD])
def test_bad_specs_name_the_problem(data, named):
    with pytest.raises(ArmlabInputError, match=None) as err:
        sweep_from_dict(data)
    assert named in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("name,text,named", [
    ("bad.toml", "kind = 'workspace\n", "malformed spec file"),
    ("bad.yaml", "kind: [workspace\n", "malformed spec file"),
    ("bad.json", "{}", "must end in .toml"),
])
def test_malformed_files(tmp_path, name, text, named):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ArmlabInputError, match=named):
        load_sweep(path)


def test_missing_file(tmp_path):
    with pytest.raises(ArmlabInputError, match="nothere.toml"):
        load_sweep(tmp_path / "nothere.toml")


def test_yaml_and_toml_agree(tmp_path):
    (tmp_path / "a.toml").write_text("kind = 'workspace'\n[grid]\nsamples = [5, 6]\n")
    (tmp_path / "a.yaml").write_text("kind: workspace\ngrid:\n  samples: [5, 6]\n")
    ids = [[s.id for s in load_sweep(tmp_path / n).scenarios] for n in ("a.toml", "a.yaml")]
    assert ids[0] == ids[1]


def test_balsi_kind_checks_its_params():
    with pytest.raises(ArmlabInputError, match="grid.case must be one of"):
        sweep_from_dict({"kind": "balsi", "grid": {"case": ["hover"]}})
    sweep = sweep_from_dict({"kind": "balsi", "grid": {"identifier": ["balsi", "none"]}})
    assert [s.params["identifier"] for s in sweep.scenarios] == ["balsi", "none"]


@pytest.mark.parametrize("name", ["delay-stability", "predictor-accuracy", "ga-seeds", "es-tuning", "es-tuning-fast",
                                  "delay-stability-fast", "predictor-accuracy-fast",
                                  "ga-seeds-fast"])
def test_shipped_specs_load(name):
    from armlab.batch.spec import builtin_specs

    assert name in builtin_specs()
    sweep = load_sweep(name)
    assert sweep.name == name and len(sweep.scenarios) >= 3


def test_delay_kind_rejects_bad_values():
    with pytest.raises(ArmlabInputError, match="grid.model_error must be > -1"):
        sweep_from_dict({"kind": "delay", "grid": {"model_error": [-1.0]}})
    with pytest.raises(ArmlabInputError, match="grid.predictor must be one of"):
        sweep_from_dict({"kind": "delay", "grid": {"predictor": ["smith"]}})


@pytest.mark.parametrize("typo, suggestion", [("robust-nois", "'robust-noise'"),
                                              ("delay-stabilty", "'delay-stability'"),
                                              ("ga-seed", "'ga-seeds'")])
def test_a_misspelt_shipped_spec_is_suggested(typo, suggestion):
    with pytest.raises(ArmlabInputError, match="did you mean") as info:
        load_sweep(typo)
    assert suggestion in str(info.value)


def test_an_unknown_spec_lists_every_shipped_one():
    from armlab.batch.spec import builtin_specs

    with pytest.raises(ArmlabInputError) as info:
        load_sweep("zzzz")
    assert all(name in str(info.value) for name in builtin_specs())


def test_sweep_help_lists_every_shipped_spec(capsys):
    from armlab.batch.spec import builtin_specs
    from armlab.cli import main

    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split()).replace("- ", "-")
    for name in builtin_specs():
        if not name.endswith("-fast"):
            assert name in text, name
