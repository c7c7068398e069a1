"""Running the diagrams: the simulator with its divergence watches
(:mod:`~armlab.simulation.simulate`), the delayed loop's run and its logs
(:mod:`~armlab.simulation.delay`), and the delayed loop's compiled path, which runs the
same parts without a Drake diagram (:mod:`~armlab.simulation.delay_kernel`). The
builders themselves live in :mod:`armlab.diagrams`; the experiments above call these."""
