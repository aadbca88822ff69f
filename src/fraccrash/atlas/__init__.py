"""Parameter atlases: many independent simulations over a grid, each classified by its impact script.

See :mod:`fraccrash.atlas.run` for the pieces and how they join.
"""

from .run import (
    ATLAS,
    ERROR_SCRIPT,
    FORMAT,
    MANIFEST,
    MAX_AXES,
    PARTIAL,
    SCRIPT_ORDER,
    AtlasRun,
    AtlasSpec,
    AtlasStore,
    AtlasTable,
    Axis,
    ExecutorHandle,
    InProcessExecutor,
    Progress,
    check_scheduler_address,
    default_batch_size,
    evaluate_batch,
    evaluate_point,
    format_row,
    make_executor,
    make_spec,
    parse_vary,
    read_atlas,
    run_atlas,
)

__all__ = ["ATLAS", "ERROR_SCRIPT", "FORMAT", "MANIFEST", "MAX_AXES", "PARTIAL", "SCRIPT_ORDER", "AtlasRun",
           "AtlasSpec", "AtlasStore", "AtlasTable", "Axis", "ExecutorHandle", "InProcessExecutor", "Progress",
           "check_scheduler_address", "default_batch_size", "evaluate_batch", "evaluate_point", "format_row",
           "make_executor", "make_spec", "parse_vary", "read_atlas", "run_atlas"]
