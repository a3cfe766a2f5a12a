"""Studies of many runs: run specs, the executor and its store, the Dask glue, the robustness study's
summary and recommendation (its tables and figures: :mod:`acpp_drake.reports.robustness`).
"""

from acpp_drake.studies.cluster import LOCAL_WORKER_CONFIG, check_dask_address, executor_for
from acpp_drake.studies.executor import (
    STORE_VERSION,
    RunFailure,
    RunStore,
    execute_all,
    progress_printer,
    run_key,
    timed,
)
from acpp_drake.studies.robustness import (
    MIN_SUCCESS_RATE,
    RECORD_KEYS,
    DesignOutcomes,
    draw_true_plants,
    outcome_arrays,
    paired_answer,
    paired_difference,
    paired_settling_differences,
    recommend,
    run_outcome,
    success_interval,
    summarize_laws,
)
from acpp_drake.studies.specs import (
    CONTROLLERS,
    FULL_PARAMETER_CONTROLLERS,
    TASK_CONTROLLERS,
    TASK_SPACE_KINDS,
    JointSpaceRun,
    OperationalSpaceRun,
    TaskSpaceRun,
)

__all__ = [
    "CONTROLLERS",
    "FULL_PARAMETER_CONTROLLERS",
    "LOCAL_WORKER_CONFIG",
    "MIN_SUCCESS_RATE",
    "RECORD_KEYS",
    "STORE_VERSION",
    "TASK_CONTROLLERS",
    "TASK_SPACE_KINDS",
    "DesignOutcomes",
    "JointSpaceRun",
    "OperationalSpaceRun",
    "RunFailure",
    "RunStore",
    "TaskSpaceRun",
    "check_dask_address",
    "draw_true_plants",
    "execute_all",
    "executor_for",
    "outcome_arrays",
    "paired_answer",
    "paired_difference",
    "paired_settling_differences",
    "progress_printer",
    "recommend",
    "run_key",
    "run_outcome",
    "success_interval",
    "summarize_laws",
    "timed",
]
