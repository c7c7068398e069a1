"""Shared test settings: hypothesis runs are derandomized so CI is reproducible."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "armlab", derandomize=True, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "armlab"))
