"""Figures of merit of a run, computed from its logs: one place for scoring.

* :mod:`armlab.scoring.tracking`: tail and whole-run tracking errors, settling, the
  status (``ok`` / ``poor`` / ``diverged``) and what stopped a run, for every loop;
* :mod:`armlab.scoring.delay`: the figures of merit of a delayed run (windows, status,
  peak torques, prediction error), for the diagram's and the compiled loop's runs;
* :mod:`armlab.scoring.torque_prediction`: how well an estimate predicts the torque
  (the identified part, against the plant's own inverse dynamics);
* :mod:`armlab.scoring.balsi`, :mod:`armlab.scoring.balsi_arm`: the summaries of a
  BaLSI run (two-link, any serial arm) and their tables.

Scoring reads logs and models; it builds and runs nothing (the diagrams are in
:mod:`armlab.diagrams`, the runs in :mod:`armlab.experiments`).
"""
