"""The results of a solved jump: the paper's numbers (``paper``), the metrics of the
Results section (``metrics``), the files other tools read (``exports``), the figures
(``figures``), the HTML report (``report``) and all of them in one folder (``files``).

World frame everywhere: x fore-aft (anterior positive), y up, z to the right.
"""

from msk_services.results.contact import SpringEvent, spring_events
from msk_services.results.decimate import keep_extremes
from msk_services.results.exports import (
    EXPORTS,
    export_texts,
    grf_labels,
    read_storage,
    write_excitations_csv,
    write_exports,
    write_mot,
    write_sto,
)
from msk_services.results.files import jsonable, write_all, write_outputs
from msk_services.results.metrics import (
    ONSET_MIN_PEAK,
    ONSET_TIE_S,
    jump_metrics,
    never_left_ground,
    no_liftoff_text,
    onset_time,
    outside_subjects,
    within_subjects,
)
from msk_services.results.paper import (
    ANGLE_FIGURES,
    DISTAL,
    ONSET_MUSCLES,
    PAPER,
    PROXIMAL,
    SHORT,
    TABLE_V_MODEL_CM,
    TABLE_V_SUBJECTS_CM,
    PaperValue,
)
from msk_services.results.report import (
    comparison_rows,
    countermovement_text,
    renewed_contact_text,
    step_check_html,
    write_report,
)
from msk_services.results.step import STEP_LEVELS, step_check_metrics

__all__ = [
    "ANGLE_FIGURES",
    "DISTAL",
    "EXPORTS",
    "ONSET_MIN_PEAK",
    "ONSET_MUSCLES",
    "ONSET_TIE_S",
    "PAPER",
    "PROXIMAL",
    "SHORT",
    "STEP_LEVELS",
    "TABLE_V_MODEL_CM",
    "TABLE_V_SUBJECTS_CM",
    "PaperValue",
    "SpringEvent",
    "comparison_rows",
    "countermovement_text",
    "export_texts",
    "grf_labels",
    "jsonable",
    "jump_metrics",
    "keep_extremes",
    "never_left_ground",
    "no_liftoff_text",
    "onset_time",
    "outside_subjects",
    "read_storage",
    "renewed_contact_text",
    "spring_events",
    "step_check_html",
    "step_check_metrics",
    "within_subjects",
    "write_all",
    "write_excitations_csv",
    "write_exports",
    "write_mot",
    "write_outputs",
    "write_report",
    "write_sto",
]
