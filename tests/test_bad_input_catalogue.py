"""The bad-input catalogue: every malformed input costs one line naming it, exit 2.

Across every command (and below, the public Python API): the CLI prints exactly one
line ``armlab: error: ...`` that contains the offending value, exits with status 2,
prints no traceback, writes nothing to stdout, and leaves ``--out`` uncreated.
"""

from pathlib import Path

import numpy as np
import pytest

from armlab.cli import main
from armlab.errors import ArmlabInputError

OUT = "{out}"  # replaced by a fresh folder per case
LAB6 = str(Path(__file__).resolve().parents[1] / "examples" / "data" / "lab6.urdf")
DATA = Path(__file__).resolve().parent / "data"
#: Bad URDF fixtures under tests/data (each one edit away from a good two-link arm).
NAN_ORIGIN, INF_ORIGIN = str(DATA / "bad_nan_origin.urdf"), str(DATA / "bad_inf_origin.urdf")
DUP_JOINT, DUP_LINK = str(DATA / "bad_duplicate_joint.urdf"), str(DATA / "bad_duplicate_link.urdf")
NEG_DAMPING = str(DATA / "bad_negative_damping.urdf")
MIMIC_ON, MIMIC_OFF = str(DATA / "bad_mimic_on_chain.urdf"), str(DATA / "bad_mimic_off_chain.urdf")
MASSLESS = str(DATA / "bad_massless_inertia.urdf")
#: Bad URDFs: lab6 with one edit each (old text, new text).
URDF_EDITS = {
    "urdf_not_xml": ('<robot name="lab6">', '<robot name="lab6" <<'),
    "urdf_branching": ('<link name="camera_link"/>',
                       '<link name="camera_link"/><link name="probe"><inertial><mass '
                       'value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" '
                       'ixz="0" iyz="0"/></inertial></link><joint name="probe_joint" '
                       'type="revolute"><parent link="camera_link"/><child link="probe"/>'
                       '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" '
                       'velocity="1"/></joint>'),
    "urdf_floating": ('<joint name="mount_joint" type="fixed">',
                      '<joint name="mount_joint" type="floating">'),
    "urdf_no_limits": ('<limit lower="-3.1416" upper="3.1416" effort="150" velocity="3.15"/>'
                       '<dynamics damping="0.5"/></joint>\n  <joint name="elbow_joint"',
                       '<dynamics damping="0.5"/></joint>\n  <joint name="elbow_joint"'),
    "urdf_bad_inertia": ('ixx="0.0002" ixy="0" ixz="0" iyy="0.0003"',
                         'ixx="-0.0002" ixy="0" ixz="0" iyy="0.0003"'),
}

CLI = [
    # model
    (["model", "--arm", "middle"], "'middle'"),
    (["model", "--gravity", "nan"], "'nan'"),
    (["model", "--gravity", "-9.81"], "-9.81"),
    (["model", "verify", "--samples", "0", "--out", OUT], "'0'"),
    (["model", "verify", "--samples", "ten", "--out", OUT], "'ten'"),
    (["model", "verify", "--seed", "-1", "--out", OUT], "-1"),
    (["model", "verify", "--urdf", "/no/such/baxter.urdf", "--out", OUT], "/no/such/baxter.urdf"),
    (["model", "terms", "--q", "0,0,0"], "7 entries, got 3"),
    (["model", "terms", "--q", "0,0,0,nan,0,0,0"], "--q[3] is nan"),
    (["model", "terms", "--q", "0,0,0,0,0,0,inf"], "--q[6] is inf"),
    (["model", "terms", "--q", "0,a,0,0,0,0,0"], "'0,a,0,0,0,0,0'"),
    # workspace
    (["workspace", "--samples", "0", "--out", OUT], "'0'"),
    (["workspace", "--resolution", "-0.1", "--out", OUT], "-0.1"),
    (["workspace", "--resolution", "inf", "--out", OUT], "'inf'"),
    # energy (Chapter 2)
    (["energy", "nominal", "--B", "1,2,3", "--out", OUT], "7 entries, got 3"),
    (["energy", "nominal", "--B", "0.001,0.0149,0.015,0.0151,0.0149,0.0151,0.0149",
      "--out", OUT], "0.001"),
    (["energy", "nominal", "--N", "0", "--out", OUT], "'0'"),
    (["energy", "nominal", "--dt", "0", "--out", OUT], "'0'"),
    (["energy", "optimize", "--method", "sgd", "--out", OUT], "'sgd'"),
    (["energy", "optimize", "--method", "es", "--es-phases", "3,3,3,3,3,3,3", "--out", OUT],
     "phi[0] = 3"),
    (["energy", "time-energy", "--gamma", "-1", "--out", OUT], "-1"),
    # energy on the plant (issue 13)
    (["energy", "optimize", "--on-plant", "--method", "es", "--friction", "-0.5,0.3",
      "--out", OUT], "-0.5"),
    (["energy", "optimize", "--on-plant", "--method", "es", "--friction", "nan,0.3",
      "--out", OUT], "nan"),
    (["energy", "optimize", "--on-plant", "--method", "nlp", "--friction", "0.5,inf",
      "--out", OUT], "inf"),
    (["energy", "optimize", "--on-plant", "--method", "es", "--payload", "-1", "--out", OUT],
     "-1"),
    (["energy", "optimize", "--on-plant", "--method", "es", "--noise", "-0.01", "--out", OUT],
     "-0.01"),
    (["energy", "optimize", "--on-plant", "--method", "ga-islands", "--out", OUT],
     "'ga-islands'"),
    (["energy", "optimize", "--method", "es", "--friction", "0.5,0.3", "--out", OUT],
     "need --on-plant"),
    (["energy", "compare-on-plant", "--friction", "0.5", "--out", OUT], "got 1"),
    (["energy", "compare-on-plant", "--friction", "0.5,-0.3", "--out", OUT], "-0.3"),
    (["energy", "compare-on-plant", "--payload", "nan", "--out", OUT], "nan"),
    (["energy", "compare-on-plant", "--noise", "0.01", "--noise-seeds", "0", "--out", OUT], "'0'"),
    (["energy", "compare-on-plant", "--noise", "0.01", "--noise-seeds", "-3", "--out", OUT],
     "'-3'"),
    (["energy", "compare-on-plant", "--noise-seeds", "3", "--out", OUT], "--noise SIGMA > 0"),
    (["energy", "sensitivity", "--method", "fast", "--out", OUT], "'fast'"),
    # delay (Chapter 3)
    (["delay", "run", "--delay", "-0.1", "--out", OUT], "-0.1"),
    (["delay", "run", "--delay", "0.015", "--out", OUT], "0.015"),
    (["delay", "run", "--delay", "7", "--out", OUT], "7.0"),
    (["delay", "run", "--delay", "0.5", "--predictor", "smith", "--out", OUT], "'smith'"),
    (["delay", "run", "--delay", "0.5", "--model-error", "-1", "--out", OUT], "-1"),
    (["delay", "run", "--delay", "0.5", "--noise", "-1e-3", "--out", OUT], "-0.001"),
    (["delay", "run", "--delay", "0.5", "--payload", "-1", "--out", OUT], "-1"),
    (["delay", "run", "--delay", "1", "--output-delay", "0.015", "--out", OUT], "0.015"),
    (["delay", "run", "--delay", "1", "--friction", "-0.1,0.3", "--out", OUT], "-0.1"),
    (["delay", "run", "--delay", "1", "--friction", "0.5,-0.3", "--out", OUT], "-0.3"),
    (["delay", "run", "--delay", "1", "--friction", "0.5", "--out", OUT], "'0.5'"),
    (["delay", "run", "--delay", "1", "--design", "robust", "--local-damping", "-2",
      "--out", OUT], "-2"),
    (["delay", "run", "--delay", "1", "--robot-model-error", "-1", "--out", OUT], "-1"),
    (["delay", "run", "--delay", "1", "--robot-model-error", "-1.5", "--out", OUT], "-1.5"),
    (["delay", "run", "--delay", "1", "--design", "best", "--out", OUT], "'best'"),
    (["delay", "run", "--delay", "1", "--quantize", "-1e-4", "--out", OUT], "-0.0001"),
    (["delay", "run", "--delay", "1", "--local-gravity", "maybe", "--out", OUT], "'maybe'"),
    (["delay", "run", "--delay", "1", "--design", "robust", "--predictor", "integral",
      "--out", OUT], "'integral'"),
    (["delay", "run", "--delay", "1", "--adaptive", "kalman", "--out", OUT], "'kalman'"),
    (["delay", "run", "--delay", "1", "--adaptive", "--design", "impedance", "--out", OUT],
     "impedance"),
    (["delay", "run", "--delay", "1", "--adaptive", "--adaptive-period", "-1", "--out", OUT],
     "-1"),
    (["delay", "study", "--parts", "everything", "--out", OUT], "'everything'"),
    # BaLSI (Chapter 4)
    (["balsi", "run", "--case", "hover", "--out", OUT], "'hover'"),
    (["balsi", "run", "--case", "regulation", "--identifier", "magic", "--out", OUT], "'magic'"),
    (["balsi", "run", "--case", "regulation", "--T", "0", "--out", OUT], "0.0"),
    (["balsi", "run", "--case", "regulation", "--V", "1,-1", "--out", OUT], "[1.0, -1.0]"),
    (["balsi", "run", "--case", "regulation", "--a", "0,0", "--out", OUT], "[0.0, 0.0]"),
    (["balsi", "run", "--case", "regulation", "--theta0", "1,2,3", "--out", OUT],
     "4 entries, got 3"),
    (["balsi", "run", "--case", "regulation", "--theta0", "100,100,100,100", "--out", OUT],
     "100.0"),
    (["balsi", "run", "--case", "regulation", "--urdf", LAB6, "--out", OUT], "--urdf"),
    (["balsi", "run", "--arm", "baxter", "--case", "energy-optimal", "--urdf", LAB6,
      "--out", OUT], "'lab6' is another arm"),
    (["balsi", "run", "--arm", "baxter", "--case", "pick-place", "--urdf", LAB6,
      "--tip", "nowhere", "--out", OUT], "no tip link 'nowhere'"),
    # sweeps and reproduce
    (["sweep", "/no/such/spec.toml", "--out", OUT], "/no/such/spec.toml"),
    (["sweep", "{spec_unknown_key}", "--out", OUT], "'colour'"),
    (["sweep", "{spec_empty_grid}", "--out", OUT], "grid.delay is empty"),
    (["sweep", "{spec_bad_type}", "--out", OUT], "'soon'"),
    (["sweep", "{spec_empty_grid}", "--scheduler", "tcp://127.0.0.1:9", "--out", OUT],
     "grid.delay is empty"),
    (["sweep", "{spec_ok}", "--scheduler", "tcp://127.0.0.1:9", "--out", OUT],
     "tcp://127.0.0.1:9"),
    (["reproduce", "--only", "everything", "--out", OUT], "'everything'"),
    (["reproduce", "--budget", "-1", "--out", OUT], "--budget must be a positive finite "
     "number, got -1.0"),
    (["reproduce", "--budget", "nan", "--out", OUT], "--budget must be a positive finite "
     "number, got nan"),
    (["nosuchcommand"], "'nosuchcommand'"),
    # URDFs of any arm (every command that takes a model)
    (["model", "--urdf", "/no/such/arm.urdf"], "/no/such/arm.urdf"),
    (["model", "--urdf", "{urdf_not_xml}"], "not well-formed XML"),
    (["model", "--urdf", LAB6, "--base", "nowhere"], "no base link 'nowhere'"),
    (["model", "verify", "--urdf", LAB6, "--tip", "nowhere", "--out", OUT],
     "no tip link 'nowhere'"),
    (["model", "--urdf", LAB6, "--base", "forearm_link", "--tip", "shoulder_link"],
     "not below link 'forearm_link'"),
    (["model", "terms", "--q", "0,0,0,0,0,0", "--urdf", "{urdf_branching}"],
     "2 chains below"),
    (["workspace", "--urdf", "{urdf_floating}", "--tip", "tool0", "--out", OUT],
     "'mount_joint' on the chain is floating"),
    (["delay", "run", "--delay", "0.5", "--urdf", "{urdf_no_limits}", "--out", OUT],
     "'shoulder_lift_joint' has no <limit>"),
    (["energy", "nominal", "--urdf", "{urdf_bad_inertia}", "--out", OUT],
     "'flange' has an inertia that is not positive definite"),
    (["energy", "optimize", "--method", "nlp", "--urdf", LAB6, "--out", OUT],
     "Baxter's 7 joints"),
    # URDFs that parse but describe no model (the loader's element checks)
    (["model", "verify", "--urdf", NAN_ORIGIN, "--out", OUT],
     f"{NAN_ORIGIN}': joint 'elbow' <origin xyz='0 nan 0.2'>"),
    (["delay", "run", "--delay", "0.1", "--urdf", INF_ORIGIN, "--out", OUT],
     f"{INF_ORIGIN}': joint 'shoulder' <origin rpy='0 inf 0'>"),
    (["delay", "run", "--delay", "0.1", "--urdf", DUP_JOINT, "--out", OUT],
     f"{DUP_JOINT}' defines joint 'elbow' twice"),
    (["balsi", "run", "--case", "pick-place", "--urdf", DUP_LINK, "--out", OUT],
     f"{DUP_LINK}' defines link 'fore' twice"),
    (["model", "--urdf", NEG_DAMPING, "--damping"],
     f"{NEG_DAMPING}': joint 'elbow' <dynamics damping='-0.5'>"),
    (["balsi", "run", "--case", "pick-place", "--urdf", NEG_DAMPING, "--out", OUT],
     "damping='-0.5'"),
    (["model", "verify", "--urdf", MIMIC_ON, "--out", OUT],
     f"{MIMIC_ON}': joint 'elbow' on the chain mimics joint 'shoulder'"),
    (["model", "--urdf", MIMIC_OFF, "--tip", "fore"],
     f"{MIMIC_OFF}': joint 'finger_joint' mimics chain joint 'elbow'"),
    (["delay", "run", "--delay", "0.1", "--urdf", MASSLESS, "--out", OUT],
     f"{MASSLESS}': link 'fore' has mass '0' kg but a non-zero inertia"),
    # run lengths
    (["delay", "run", "--delay", "0.5", "--duration", "1e6", "--out", OUT],
     "duration 1000000.0 s is longer than 60 s"),
    (["balsi", "run", "--case", "regulation", "--duration", "1e6", "--out", OUT],
     "duration 1000000.0 s is longer than 200 s"),
]


@pytest.fixture()
def specs(tmp_path):
    files = {
        "spec_unknown_key": "kind = 'delay'\ncolour = 'red'\n[grid]\ndelay = [0.1]\n",
        "spec_empty_grid": "kind = 'delay'\n[grid]\ndelay = []\n",
        "spec_bad_type": "kind = 'delay'\n[grid]\ndelay = ['soon']\n",
        "spec_ok": "kind = 'delay'\n[params]\nduration = 1.0\n[grid]\ndelay = [0.1]\n",
    }
    out = {}
    for name, text in files.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(text)
        out[name] = str(path)
    lab6 = Path(LAB6).read_text()
    for name, (old, new) in URDF_EDITS.items():
        assert old in lab6, name
        path = tmp_path / f"{name}.urdf"
        path.write_text(lab6.replace(old, new))
        out[name] = str(path)
    return out


def test_catalogue_is_large_enough():
    assert len(CLI) >= 30 and len({tuple(a) for a, _ in CLI}) == len(CLI)


@pytest.mark.parametrize("argv,named", CLI, ids=[" ".join(a[:4]) for a, _ in CLI])
def test_cli_bad_input(argv, named, tmp_path, capsys, specs):
    out = tmp_path / "out"
    argv = [a.replace(OUT, str(out)).format(**specs) if "{" in a else a for a in argv]
    code = main(argv)
    stdout, stderr = capsys.readouterr()
    lines = stderr.strip().splitlines()
    assert code == 2, stderr
    assert len(lines) == 1 and lines[0].startswith("armlab: error:"), stderr
    assert named in lines[0], lines[0]
    assert "Traceback" not in stderr and stdout == ""
    assert not out.exists()


def _api_cases():
    from armlab.batch.spec import sweep_from_dict
    from armlab.diagrams.balsi_cases import make_case
    from armlab.diagrams.delay import make_delay_diagram
    from armlab.diagrams.delay_config import DelayConfig
    from armlab.simulation.simulate import run_simulation
    from armlab.experiments.balsi import BalsiConfig
    from armlab.experiments.delay_run import DelayRunConfig
    from armlab.models.arm import load_arm
    from armlab.models.dynamics import ArmDynamics
    from armlab.models.options import ModelOptions
    from armlab.models.plant import make_arm_plant as make_baxter_plant
    from armlab.models.spring import S1SpringParams
    from armlab.models.workspace import sample_workspace
    from armlab.optimization.trajectory import check_B

    dyn = ArmDynamics()
    return [
        (lambda: dyn.mass_matrix(np.zeros(6)), "7 entries, got 6"),
        (lambda: dyn.gravity([0, 0, float("nan"), 0, 0, 0, 0]), "q[2] is nan"),
        (lambda: dyn.inverse_dynamics(np.zeros(7), np.zeros(7), [1.0] * 6), "a must have 7"),
        (lambda: make_baxter_plant("middle"), "'middle'"),
        (lambda: make_baxter_plant("right", time_step=-1.0), "-1.0"),
        (lambda: ModelOptions(gravity=float("inf")), "inf"),
        (lambda: S1SpringParams(k_eq=-5.0, x0=0.2, a=0.06, b=0.1), "-5.0"),
        (lambda: load_arm("right", ModelOptions(urdf="/no/such.urdf")), "/no/such.urdf"),
        (lambda: sample_workspace(0), "0"),
        (lambda: check_B([0.01] * 5), "got 5"),
        (lambda: DelayConfig.of(0.015), "0.015"),
        (lambda: make_delay_diagram(0.5), "takes a DelayConfig, got float"),
        (lambda: make_case("hover"), "'hover'"),
        (lambda: run_simulation(None, -1.0), "-1.0"),
        (lambda: sweep_from_dict({"kind": "delay", "grid": {"delay": [0.1]}, "x": 1}), "'x'"),
        (lambda: load_arm("right", ModelOptions(urdf=DUP_JOINT)), "joint 'elbow' twice"),
        (lambda: load_arm("right", ModelOptions(urdf=MIMIC_ON)), "mimics joint 'shoulder'"),
        (lambda: DelayRunConfig(DelayConfig.of(0.5), duration=61.0), "61.0"),
        (lambda: BalsiConfig("regulation", duration=201.0), "201.0"),
    ]


def test_api_bad_input_names_the_value():
    cases = _api_cases()
    assert len(cases) >= 14
    for call, named in cases:
        with pytest.raises(ArmlabInputError) as err:
            call()
        message = str(err.value)
        assert named in message and "\n" not in message, message
