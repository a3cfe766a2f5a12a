"""Studies of many runs: run specs, the executor and its store, the Dask glue, the robustness study's
summary and recommendation, and its tables and figures.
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
from acpp_drake.studies.figures import (
    law_tables,
    paired_table,
    plot_min_eigenvalue_cdf,
    plot_paired_differences,
    plot_settling_times,
    plot_success_rates,
    rule_gains_table,
    write_runs_csv,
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

__all__ = ["CONTROLLERS", "FULL_PARAMETER_CONTROLLERS", "JointSpaceRun", "OperationalSpaceRun", "TASK_CONTROLLERS", "TASK_SPACE_KINDS", "TaskSpaceRun", "RunFailure", "RunStore", "STORE_VERSION", "execute_all", "progress_printer", "run_key", "timed", "LOCAL_WORKER_CONFIG", "check_dask_address", "executor_for", "DesignOutcomes", "MIN_SUCCESS_RATE", "RECORD_KEYS", "draw_true_plants", "outcome_arrays", "paired_answer", "paired_difference", "paired_settling_differences", "recommend", "run_outcome", "success_interval", "summarize_laws", "law_tables", "paired_table", "plot_min_eigenvalue_cdf", "plot_paired_differences", "plot_settling_times", "plot_success_rates", "rule_gains_table", "write_runs_csv"]
