"""Headless evaluation: HRT-ML's study design played by simulated humans (`hrtml eval`).

The paper's design is participants x feedback modes x layouts, each
participant's trials in a randomized order:

- `plan`: the participants (a sampled population or copies of one human
  model), their trials, orders and seeds (`plan_trials`), early name checks;
- `run`: `run_eval` plays the trials the store does not already have
  (resumable through the trials' settings keys) with an executor (`executor`:
  the plugin kind; the built-in ``local`` one runs parallel worker processes,
  each writing into the same SQLite store, ``ray`` runs Ray tasks whose rows
  the driver writes, see `shipped`);
- `metrics`: `trial_metrics` and `summarize` recompute the per-layout,
  per-mode figures from the store alone (see docs/evaluation.md).

The robot, its feedback modes and the session loop are the ones people play
with; only the human is simulated. Results are simulations, not a study.
"""

from hrtml_core.evaluation.executor import (
    DEFAULT_EXECUTOR,
    EvalJob,
    ExecutorOptions,
    TrialExecutor,
    build_executor,
)
from hrtml_core.evaluation.metrics import (
    CSV_COLUMNS,
    FIXED_MODES,
    INITIAL_MODE,
    READING_TICKS,
    TrialMetrics,
    layout_rank,
    mode_rank,
    paired_comparison,
    summarize,
    trial_metrics,
)
from hrtml_core.evaluation.plan import (
    DEFAULT_HUMANS,
    DEFAULT_LAYOUTS,
    DEFAULT_MODES,
    DEFAULT_PARTICIPANTS,
    MODE_ORDER,
    EvalError,
    Participant,
    TrialSpec,
    check_names,
    derive_seed,
    participants,
    plan_trials,
    trial_order,
)
from hrtml_core.evaluation.run import (
    MP_CONTEXT,
    STORE_COMMIT_EVERY,
    STORE_TIMEOUT,
    EvalRun,
    EvalSink,
    TrialResult,
    build_human,
    default_workers,
    reading_ticks_of,
    run_eval,
    run_trial,
)

__all__ = [
    "CSV_COLUMNS",
    "DEFAULT_EXECUTOR",
    "DEFAULT_HUMANS",
    "DEFAULT_LAYOUTS",
    "DEFAULT_MODES",
    "DEFAULT_PARTICIPANTS",
    "FIXED_MODES",
    "INITIAL_MODE",
    "MODE_ORDER",
    "MP_CONTEXT",
    "READING_TICKS",
    "STORE_COMMIT_EVERY",
    "STORE_TIMEOUT",
    "EvalError",
    "EvalJob",
    "EvalRun",
    "EvalSink",
    "ExecutorOptions",
    "Participant",
    "TrialExecutor",
    "TrialMetrics",
    "TrialResult",
    "TrialSpec",
    "build_executor",
    "build_human",
    "check_names",
    "default_workers",
    "derive_seed",
    "layout_rank",
    "mode_rank",
    "paired_comparison",
    "participants",
    "plan_trials",
    "reading_ticks_of",
    "run_eval",
    "run_trial",
    "summarize",
    "trial_metrics",
    "trial_order",
]
