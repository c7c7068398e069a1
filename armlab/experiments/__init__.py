"""armlab's experiments as a typed Python API: a frozen config in, a result out.

Every ``armlab`` command is a thin shell over one function here (parse the flags into
the config, call, write, print); ``armlab reproduce``, the batch kinds
(:mod:`armlab.batch`) and users' scripts call the same functions. Nothing here parses
arguments or prints. Each result has ``to_json()`` (the record the command prints
with ``--json``) and, where the experiment has artefacts, ``write(folder)`` (figures,
logs, JSON; atomically).

========================  ==================================  =========================
module                    call                                config -> result
========================  ==================================  =========================
``model``                 ``describe_model``                  ModelConfig -> ModelDescription
``model``                 ``verify_model``                    VerifyConfig -> VerifyResult
``model``                 ``model_terms``                     TermsConfig -> TermsResult
``model``                 ``regressor_report``                RegressorConfig -> RegressorReport
``workspace``             ``run_workspace``                   WorkspaceConfig -> WorkspaceResult
``energy_nominal``        ``run_nominal``                     NominalConfig -> NominalResult
``energy_optimize``       ``run_optimize``                    OptimizeConfig -> OptimizeResult
``energy_sensitivity``    ``run_energy_sensitivity``          SensitivityConfig -> SensitivityResult
``energy_time``           ``run_time_energy``                 TimeEnergyConfig -> TimeEnergyResult
``delay_run``             ``run_delay``                       DelayRunConfig -> DelayResult
``delay_study``           ``run_delay_study``                 DelayStudyConfig -> DelayStudyResult
``balsi``                 ``run_balsi``                       BalsiConfig -> BalsiResult
``balsi_arm``             ``run_balsi_arm``                   BalsiArmConfig -> BalsiArmResult
========================  ==================================  =========================

Example::

    from armlab.diagrams.delay_config import DelayConfig
    from armlab.experiments.delay_run import DelayRunConfig, run_delay

    r = run_delay(DelayRunConfig(DelayConfig.of(delay=1.0, predictor="rollout")))
    print(r.status, r.max_abs_error_rad)
    r.write("results/delay")
"""
