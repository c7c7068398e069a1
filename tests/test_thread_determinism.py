"""Same bytes with one BLAS/OpenMP thread and with the default: no result may depend on
how a linear-algebra library splits its work (docs: design, "Deterministic, on every
machine").

Each command runs twice in a fresh process, once with every threading knob at 1 and
once with none set; their JSON records, less wall-clock figures, must be equal to the
bit. A result that hashed a computed float, or that came out of a threaded reduction,
fails here.
"""

import json
import os
import subprocess
import sys

import pytest

THREAD_KNOBS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMBA_NUM_THREADS")
COMMANDS = {
    "delay robust": ["delay", "run", "--delay", "0.5", "--design", "robust", "--duration",
                     "2", "--model-error", "0.1", "--noise", "1e-4", "--seed", "3"],
    "energy es": ["energy", "optimize", "--method", "es"],
    "balsi regulation": ["balsi", "run", "--case", "regulation", "--duration", "3",
                         "--no-figures"],
}
#: Keys that measure the machine, not the run.
TIMING_WORDS = ("wall", "_ms", "build_s", "realtime", "timing", "seconds_per")


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items()
                if not any(w in k for w in TIMING_WORDS)}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _run(argv, tmp_path, threads):
    env = {k: v for k, v in os.environ.items() if k not in THREAD_KNOBS}
    if threads is not None:
        env.update({k: str(threads) for k in THREAD_KNOBS})
    # the same relative --out in a folder of its own: the record names its folder
    cwd = tmp_path / f"threads_{threads}"
    cwd.mkdir()
    proc = subprocess.run([sys.executable, "-m", "armlab", *argv, "--json", "--out", "out"],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.dumps(_strip(json.loads(proc.stdout)), sort_keys=True)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_one_thread_and_default_threads_give_the_same_bytes(name, tmp_path):
    argv = COMMANDS[name]
    assert _run(argv, tmp_path, 1) == _run(argv, tmp_path, None)
