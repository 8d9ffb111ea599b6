"""Reports of SITL runs: the paper's figures, a metrics table and Rerun recordings."""

from gcs_tools.report.figures import (
    FIGURE_KEYS,
    LabelledRun,
    paper_figures,
    save_figures,
    skipped_figures,
)
from gcs_tools.report.report import ReportResult, ReportRun, run_role, write_report
from gcs_tools.report.rerun_log import read_positions_ned_m, write_rrd
from gcs_tools.report.tables import (
    metrics_table,
    saturation_times,
    settling_times,
    write_table,
)

__all__ = [
    "FIGURE_KEYS",
    "LabelledRun",
    "ReportResult",
    "ReportRun",
    "metrics_table",
    "paper_figures",
    "read_positions_ned_m",
    "run_role",
    "save_figures",
    "saturation_times",
    "settling_times",
    "skipped_figures",
    "write_report",
    "write_rrd",
    "write_table",
]
