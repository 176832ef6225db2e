"""The reproduction app (``pip install "agonist[experiments]"``), on top of the library and never
imported by it:

- ``cli`` (the ``agonist`` command), ``experiment`` (what an experiment is, how one registers) and
  ``registry`` (the experiments by name), ``config`` (the packaged TOML configurations and their
  schema), ``folders`` and ``runs`` (what a run leaves on disk), ``sweep`` (grids of runs, local or
  on Ray);
- ``harness``: what several studies share: an arm run on a path (``arm_on_path``), the plant and
  the law from a configuration (``plant_law``), the linear baselines (``baselines``);
- ``studies``: one module per experiment or family of them (papers 000, 001 and 002, the faults,
  the singularity, the model error, figure8-hardware, any-arm, figure8-franka);
- ``reports``: the figures, the videos, report.html and the docs pages;
- ``analysis``: energy, tracking, torque rates, phases and the statistics of the sweeps."""
