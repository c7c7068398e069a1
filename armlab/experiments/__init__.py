"""armlab's experiments as a typed Python API: a frozen config in, a result out.

Every ``armlab`` command is a thin shell over one function here (parse the flags into
the config, call, write, print); ``armlab reproduce``, the batch kinds
(:mod:`armlab.batch`) and users' scripts call the same functions. Nothing here parses
arguments or prints. Each result has ``to_json()`` (the record the command prints
with ``--json``) and, where the experiment has artefacts, ``write(folder)`` (figures,
logs, JSON; atomically).

===========================  ==============================  ======================================
module                       call                            config -> result
===========================  ==============================  ======================================
``model``                    ``describe_model``              ModelConfig -> ModelDescription
``model``                    ``verify_model``                VerifyConfig -> VerifyResult
``model``                    ``model_terms``                 TermsConfig -> TermsResult
``model``                    ``regressor_report``            RegressorConfig -> RegressorReport
``workspace``                ``run_workspace``               WorkspaceConfig -> WorkspaceResult
``energy_setup``             ``EnergySetup``                 the energy cost of a config
``energy_nominal``           ``run_nominal``                 NominalConfig -> NominalResult
``energy_optimize``          ``run_optimize``                OptimizeConfig -> OptimizeResult
``energy_sensitivity``       ``run_energy_sensitivity``      SensitivityConfig -> SensitivityResult
``energy_time``              ``run_time_energy``             TimeEnergyConfig -> TimeEnergyResult
``energy_on_plant``          ``run_optimize_on_plant``       OnPlantConfig -> OnPlantResult
``energy_on_plant_compare``  ``run_compare_on_plant``        CompareConfig -> CompareResult
``energy_on_plant_seeds``    ``run_noise_seeds``             NoiseSeedsConfig -> NoiseSeedsResult
``delay_run``                ``run_delay``                   DelayRunConfig -> DelayResult
``delay_studies``            ``run_case`` and the studies    the pieces of the delay study
``delay_study``              ``run_delay_study``             DelayStudyConfig -> DelayStudyResult
``robust_delay``             ``run_box_point`` and the rest  the robust design's evidence
``delay_adaptive``           ``run_adaptive_study``          AdaptiveStudyConfig -> rows
``balsi``                    ``run_balsi``                   BalsiConfig -> BalsiResult
``balsi_arm``                ``run_balsi_arm``               BalsiArmConfig -> BalsiArmResult
``balsi_region``             ``run_region``                  seeded points -> rows
``arm_gallery``              ``run_gallery``                 GalleryConfig -> GalleryResult
``result``                   ``Result``                      the base of the record results
===========================  ==============================  ======================================

Example::

    from armlab.diagrams.delay_config import DelayConfig
    from armlab.experiments.delay_run import DelayRunConfig, run_delay

    r = run_delay(DelayRunConfig(DelayConfig.of(delay=1.0, predictor="rollout")))
    print(r.status, r.max_abs_error_rad)
    r.write("results/delay")
"""
