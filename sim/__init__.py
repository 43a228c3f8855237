"""Simulation: the Boolean network model, the e-puck world, the coupling and the trial runners.

The readable reference (:func:`run_reference`, :class:`EpuckEnv`) and the compiled batch kernel
(:func:`simulate`, :func:`evaluate`) share the configuration objects (:class:`WorldConfig`,
:class:`TaskConfig`, :class:`Coupling`) and the physics functions of :mod:`sim.world`, and agree
bit for bit.
"""

from sim.coupling import LIGHT_CODES, Coupling, light_code_table
from sim.env import EpuckEnv
from sim.kernel import Evaluation, KernelNetwork, evaluate, kernel_network, simulate
from sim.network import BooleanNetwork, random_network
from sim.network_io import from_bnet, from_json, load_network, network_from_dict, network_to_dict, save_network, to_bnet, to_json
from sim.reference import run_reference
from sim.scoring import errors_from_sums, phase_coefficients, phase_layout, trial_error
from sim.task import TaskConfig
from sim.trace import Trace
from sim.trials import TrialBatch, TrialSpec, batch_of, make_trials, noise_arrays
from sim.world import WorldConfig, light_sector, move

__all__ = [
    "LIGHT_CODES", "Coupling", "light_code_table", "EpuckEnv", "Evaluation", "KernelNetwork", "evaluate",
    "kernel_network", "simulate", "BooleanNetwork", "random_network", "from_bnet", "from_json", "load_network",
    "network_from_dict", "network_to_dict", "save_network", "to_bnet", "to_json", "run_reference",
    "errors_from_sums", "phase_coefficients", "phase_layout", "trial_error", "TaskConfig", "Trace", "TrialBatch",
    "TrialSpec", "batch_of", "make_trials", "noise_arrays", "WorldConfig", "light_sector", "move",
]
