"""Crash-test pulses: reading standard channel formats, SAE J211 processing, crash metrics, writing.

``read_pulse`` (CSV, ISO-MME folder or .zip, NHTSA X-Y) -> ``process`` (time zero, zero offset, CFC
filter, integration) -> ``metrics_of`` (delta-v, crush, restitution, ESW, stiffness, energy, OLC, ASI;
null with a reason where the record cannot support them) -> :mod:`.comparison` (which rod law fits).
Simulated SI results give the same metrics through ``metrics_from_result`` and travel as files through the writers.
"""

from .metrics import METRIC_KEYS, PulseMetrics, compute_metrics, metrics_from_result, metrics_of
from .processing import AUTO, CFC_CLASSES, DEFAULT_CFC, ProcessedPulse, cfc_filter, j211_coefficients, process
from .readers import G0, Pulse, read_pulse
from .writers import (
    iso_mme_files,
    pulse_csv_bytes,
    pulse_from_result,
    result_pulse,
    write_files,
    write_result_csv,
    write_result_iso_mme,
)

__all__ = [
    "AUTO",
    "CFC_CLASSES",
    "DEFAULT_CFC",
    "G0",
    "METRIC_KEYS",
    "ProcessedPulse",
    "Pulse",
    "PulseMetrics",
    "cfc_filter",
    "compute_metrics",
    "iso_mme_files",
    "j211_coefficients",
    "metrics_from_result",
    "metrics_of",
    "process",
    "pulse_csv_bytes",
    "pulse_from_result",
    "read_pulse",
    "result_pulse",
    "write_files",
    "write_result_csv",
    "write_result_iso_mme",
]
