"""Parameter atlases: many independent simulations, each classified by its impact script.

The paper (section 5) asks to "numerically recover all possible scripts for the system with two
viscoelastic rods"; an atlas does so over a grid of one to three dotted parameters.

Pieces, each usable on its own:

* :mod:`.spec`: :func:`parse_vary` / :func:`make_spec`: grid axes ``NAME=START:STOP:COUNT`` (linear or log spacing)
  and the :class:`AtlasSpec` that fixes a run (model, axes, scheme, dt, t_end).
* :func:`evaluate_point` / :func:`evaluate_batch`: one grid point -> one plain-dict row (the columns of
  :meth:`AtlasSpec.columns`). Inadmissible points (e.g. tau_f >= tau_x, eq. 5) give a row with an
  ``error`` message instead of a result; they never stop the sweep.
* Executors (:mod:`fraccrash.executor`): anything with the :class:`concurrent.futures.Executor`
  interface. Work is shipped in batches of grid points so that the per-task overhead (pickling,
  scheduling, the numba cache load on a fresh worker) is shared.
* :mod:`.store`: :class:`AtlasStore`: the resumable on-disk store. ``DIR/manifest.json`` fixes the run's identity;
  ``DIR/partial.csv`` is append-only, one fsync'd write per completed batch, rows in completion order
  with their grid index; ``DIR/atlas.csv`` is written atomically at the end, rows in grid index order.
  A run killed at any moment and started again computes only the missing points.
* :mod:`.run`: :func:`run_atlas`: the loop joining them, reporting a
  :class:`~fraccrash.progress.Progress` (rate, time remaining) through a callback. The library prints
  nothing.

Parameters are the model's dimensionless values (as in :meth:`fraccrash.model.Model.with_values`),
for SI model files too, and so are every time and figure in the rows.
"""

from .run import AtlasRun, default_batch_size, run_atlas
from .spec import MAX_AXES, AtlasSpec, Axis, evaluate_batch, evaluate_point, make_spec, parse_vary
from .store import (ATLAS, ERROR_SCRIPT, FORMAT, MANIFEST, PARTIAL, SCRIPT_ORDER, AtlasStore, AtlasTable, format_row,
                    read_atlas)

__all__ = ["ATLAS", "ERROR_SCRIPT", "FORMAT", "MANIFEST", "MAX_AXES", "PARTIAL", "SCRIPT_ORDER", "AtlasRun",
           "AtlasSpec", "AtlasStore", "AtlasTable", "Axis", "default_batch_size", "evaluate_batch",
           "evaluate_point", "format_row", "make_spec", "parse_vary", "read_atlas", "run_atlas"]
