"""Command lines of the examples when sphinx-gallery runs them (``reset_argv``).

The scripts keep their argparse ``main()``; under the gallery they get the flags a user
would pass for a short run, and ``--out`` points at a scratch folder (the gallery shows
the figures it captures from matplotlib; the PNG files the scripts also write stay out
of the source tree).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

#: the flags each script is run with: the scripts' own short defaults, spelled out
#: (the four run in about 20 s on 2 cores, once the Numba kernels are cached)
GALLERY_ARGS = {
    "delayed_arm.py": ["--delay", "0.5", "--duration", "6"],
    "delayed_other_arm.py": ["--delay", "0.3", "--duration", "6"],
    "balsi_two_link.py": ["--case", "regulation", "--duration", "10"],
    "es_energy_map.py": ["--max-iterations", "2000"],
}

_OUT = None


def reset_argv(gallery_conf, script_vars):
    """``sys.argv[1:]`` for one example."""
    global _OUT
    if _OUT is None:
        _OUT = tempfile.mkdtemp(prefix="armlab-gallery-")
    name = Path(script_vars["src_file"]).name
    return GALLERY_ARGS.get(name, []) + ["--out", _OUT]
