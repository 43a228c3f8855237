"""Finite-state machines of networks seen from their inputs and outputs.

* :mod:`bnanalysis.fsa.machine` -- deterministic Mealy machines, Moore's partition refinement;
* :mod:`bnanalysis.fsa.network` -- the machine of a network (attractors, held words, the clap pulse);
* :mod:`bnanalysis.fsa.files` -- ``fsa.json``, DOT, GraphML and a picture;
* :mod:`bnanalysis.fsa.campaign` -- the machine of every final network of a campaign;
* :mod:`bnanalysis.fsa.examples` -- hand-built networks with known machines.
"""

from bnanalysis.fsa.machine import MealyMachine, equivalence_classes, minimise
from bnanalysis.fsa.network import START, cycle_output, machine_trace, mealy_machine, network_machine

__all__ = ["MealyMachine", "START", "cycle_output", "equivalence_classes", "machine_trace", "mealy_machine", "minimise", "network_machine"]
