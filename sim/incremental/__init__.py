"""Exact incremental re-simulation after a one-entry change of a truth table (bit-sliced, numba).

Local search evaluates networks that differ from the current one in one truth-table entry ``(node, row)``.  In a
trial, the changed network behaves exactly like the current one until the first step at which it reads that entry;
once its trajectory comes back to the stored one (the same state of the relevant nodes and a bit-identical pose at
the start of a step), it again behaves like the current one until the next step at which the stored trajectory reads
the entry.

* :mod:`sim.incremental.stored` -- the stored trajectories of the current network (:class:`StoredTrajectories`,
  :func:`record_stored`) and the facts read from them: which trials read an entry, which nodes are relevant.
* :mod:`sim.incremental.resimulate` -- one candidate's re-simulation from the stored trajectories (merges, the lower
  bound for early rejection) and the :func:`commit` of an accepted one.
* :mod:`sim.incremental.speculate` -- several candidates in one pass (:func:`resimulate_many`).
* :mod:`sim.incremental.composed` -- the same re-simulation for any composed task, built from its parts
  (:func:`resimulate_task`).
* :mod:`sim.incremental.lanes` -- the block and lane bookkeeping the passes share.
* :mod:`sim.incremental.simulator` -- :class:`IncrementalSimulator`, the one object a search talks to: it owns the
  stored trajectories, the lane masks and the scratch buffers, and proposes, commits and reverts flips.
"""

from __future__ import annotations

from sim.incremental.composed import resimulate_task
from sim.incremental.resimulate import Resimulation, commit, new_scratch, resimulate
from sim.incremental.simulator import IncrementalSimulator
from sim.incremental.speculate import lane_stride, max_candidates, resimulate_many
from sim.incremental.stored import (
    MAX_TRIALS,
    MIN_UPDATES,
    StoredTrajectories,
    entry_read,
    flip_words,
    record_stored,
    relevant_nodes,
    supports,
    table_masks,
    worthwhile,
)

__all__ = ["IncrementalSimulator", "StoredTrajectories", "record_stored", "resimulate", "resimulate_task", "commit", "Resimulation", "new_scratch",
           "MAX_TRIALS", "MIN_UPDATES", "supports", "worthwhile", "flip_words", "entry_read", "relevant_nodes", "table_masks",
           "resimulate_many", "max_candidates", "lane_stride"]
