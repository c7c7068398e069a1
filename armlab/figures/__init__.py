"""Figures and replays of armlab's runs: matplotlib PNGs (Agg; no window ever opens)
and self-contained HTML replay pages (Meshcat recordings).

* :mod:`armlab.figures.delay`: joint paths, torques, errors, prediction errors of
  delayed runs;
* :mod:`armlab.figures.robust`: the robust design's maps and envelopes;
* :mod:`armlab.figures.balsi`: BaLSI's estimates, events and tracking;
* :mod:`armlab.figures.arm_poses`: the arm drawn at poses along a motion;
* :mod:`armlab.figures.replay`: HTML replay pages.

Builders of diagrams live in :mod:`armlab.diagrams`; this package only draws what
runs logged.
"""
