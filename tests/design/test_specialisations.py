"""One compiled specialisation of the batch kernel serves recording, evaluation and the design's evaluator."""

from __future__ import annotations

import subprocess
import sys

SCRIPT = """
import tempfile
import numpy as np
import sim.kernel as K
from design.config import DesignConfig, paper_schedule
from design.descent import initial_network
from design.pipeline import design_run
from sim.coupling import Coupling
from sim.trials import make_trials, batch_of
from sim.task_config import TaskConfig
from sim.world import WorldConfig

cfg = DesignConfig(schedule=paper_schedule((10, 20), (60, 120)), n_train=3, n_test=2)
design_run(cfg, 1, tempfile.mkdtemp(), record=False)          # the evaluator's (edited in place) network
net = initial_network(cfg, 2)
task = TaskConfig(steps=80, clap_range=(30, 50))
specs = make_trials(3, task, net.n, 5)
K.simulate(net, specs, task=task)                             # a recording's
K.evaluate(K.kernel_network(net, Coupling()), batch_of(specs, 80, WorldConfig(), 0.5, net.n), Coupling(), WorldConfig())
print(len(K.paper_task()._composition[0].signatures))
"""


def test_the_kernel_compiles_once_for_every_caller():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == "1"
