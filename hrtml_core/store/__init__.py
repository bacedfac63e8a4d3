"""The SQLite store every trial writes into as it runs (see docs/store.md).

- `schema`: the migrations (`MIGRATIONS`, `SCHEMA_VERSION`) and opening a file at its version;
- `rows`: what is read back (`TrialRow`, `TickRow`, `Stored*`, `SurveyAnswer`);
- `sqlite`: the `Store` (write trials as they run, read them back);
- `queries`: aggregate read-only reads of a whole store (`trial_figures`, ...).

The rows a trial writes (`TrialInfo`, `TickRecord`, `EventRow`, ...) belong
to the framework (`hrtml_core.framework.records`) and are re-exported here.
"""

from hrtml_core.framework.records import (
    AssignmentRow,
    CallRow,
    EventRow,
    MessageRow,
    ModeSwitchRow,
    Outcome,
    RecordModel,
    RevisionRow,
    Role,
    Sender,
    TickRecord,
    TrialInfo,
    dumps,
    settings_key,
)
from hrtml_core.store.queries import (
    SIMULATED_HUMANS,
    TrialCounts,
    TrialFigures,
    check_store,
    connect_readonly,
    simulated_names,
    trial_figures,
)
from hrtml_core.store.rows import (
    MetricValue,
    StoredAssignment,
    StoredCall,
    StoredEvent,
    StoredMessage,
    StoredModeSwitch,
    StoredRevision,
    SurveyAnswer,
    TickRow,
    TrialRow,
    TrialStatus,
)
from hrtml_core.store.schema import APPLICATION_ID, MIGRATIONS, SCHEMA_VERSION, StoreError
from hrtml_core.store.sqlite import Store

__all__ = [
    "APPLICATION_ID", "MIGRATIONS", "SCHEMA_VERSION", "SIMULATED_HUMANS", "AssignmentRow",
    "CallRow", "EventRow", "MessageRow", "MetricValue", "ModeSwitchRow", "Outcome",
    "RecordModel", "RevisionRow", "Role", "Sender", "Store", "StoreError", "StoredAssignment",
    "StoredCall", "StoredEvent", "StoredMessage", "StoredModeSwitch", "StoredRevision",
    "SurveyAnswer", "TickRecord", "TickRow", "TrialCounts", "TrialFigures", "TrialInfo",
    "TrialRow", "TrialStatus", "check_store", "connect_readonly", "dumps", "settings_key",
    "simulated_names", "trial_figures",
]
