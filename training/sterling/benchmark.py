"""Compatibility: the benchmark is the subpackage `sterling.bench` (see its docstring). The names this
module had are re-exported so that `from sterling.benchmark import ...` keeps working, and so does a
benchmark process started before the split: its spawned workers unpickle `sterling.benchmark._job`,
`_calibration_job`, `BenchmarkConfig` and `EnvSpec` by this module's name. New code imports from
`sterling.bench.*`."""
from .bench.calibrate import (CALIBRATION_WEIGHTS, CALIBRATION_WORLDS, _calibration_job,
                              calibrate, choose_weight)
from .bench.config import (ABLATIONS, METHODS, BenchmarkConfig, EnvSpec, ground_truth_costs,
                           ranking_of, terrain_order)
from .bench.plots import COLOURS, LABELS, plot_env
from .bench.prepare import prepare_models
from .bench.report import success_table, write_report
from .bench.run import _job, run_benchmark
from .bench.trial import (CostSource, best_tier, judge, min_valid_fraction, navigator_params,
                          off_best_metres, planner_fields, run_trial, traversed, trial_start)
from .models import TierHead
from .pipeline import export_tiers as export_tier_model

__all__ = ["CALIBRATION_WEIGHTS", "CALIBRATION_WORLDS", "_calibration_job", "calibrate", "choose_weight",
           "ABLATIONS", "METHODS", "BenchmarkConfig", "EnvSpec", "ground_truth_costs", "ranking_of",
           "terrain_order", "COLOURS", "LABELS", "plot_env", "prepare_models", "success_table", "write_report",
           "_job", "run_benchmark", "CostSource", "best_tier", "judge", "min_valid_fraction", "navigator_params",
           "off_best_metres", "planner_fields", "run_trial", "traversed", "trial_start", "TierHead",
           "export_tier_model"]
