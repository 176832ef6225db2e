"""What several studies share: an arm run on a path with superimposed FICs (``arm_on_path``: the
plan, the controller, the run, its metrics), the plant and the law from a configuration's tables
(``plant_law``), the zones from a configuration's tables (``zones``) and the linear baselines the
fault suite runs beside the FIC (``baselines``)."""
