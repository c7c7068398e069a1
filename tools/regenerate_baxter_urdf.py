"""Regenerate armlab's Baxter URDF from the manufacturer's (``armlab/models/urdf/baxter.urdf``).

Run from the repository: ``python tools/regenerate_baxter_urdf.py``.
"""

from armlab.models.baxter_urdf import MANUFACTURER_URDF, URDF_PATH, derive_urdf

if __name__ == "__main__":
    URDF_PATH.write_text(derive_urdf(MANUFACTURER_URDF.read_text()))
    print(f"wrote {URDF_PATH}")
