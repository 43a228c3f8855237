"""sim._kernels.simd_update: the vector in-degree-3 update equals sim._kernels.primitives.update3 bit for bit on every
machine (AVX-512 permutes where the compile target has them, generic IR elsewhere), the kernels use it exactly where
:func:`sim._kernels.simd_update.pack` says, and both the vector and the portable kernels equal the reference runner."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from sim._kernels import primitives as pr
from sim._kernels import simd_update as su
from sim.coupling import Coupling
from sim.kernel import kernel_network, simulate
from sim.network import random_network
from sim.numba_setup import vector_target
from sim.reference import run_reference
from sim.task_config import TaskConfig
from sim.trials import make_trials

ROOT = Path(__file__).resolve().parents[3]
HAS_AVX512 = vector_target().avx512


@numba.njit
def _both(words, regs, masks, free, n):
    """(update3's words, the vector update's words, the rows' count of pack_rows, that of pack) from the same words."""
    a = words.copy()
    pr.update3(a, pr.pack3(regs, masks, free), np.zeros(free.size, dtype=np.uint64))
    b = words.copy()
    rows = su.pack_rows(regs, masks, free, n)
    if rows.shape[0] > 0:
        su.update(b, rows)
    return a, b, rows.shape[0], pr.pack3v(regs, masks, free, n).shape[0]


@numba.njit
def _available():
    return su.available()


def _random_case(rng, n, f):
    free = np.sort(rng.choice(n, f, replace=False)).astype(np.int64)
    regs = rng.integers(0, n, size=(n, 3)).astype(np.int64)
    # words of every lane pattern, and truth tables that differ from lane to lane (as the re-simulation's are)
    masks = rng.integers(0, 2**63, (n, 8)).astype(np.uint64) * np.uint64(2) + rng.integers(0, 2, (n, 8)).astype(np.uint64)
    words = rng.integers(0, 2**63, n).astype(np.uint64) * np.uint64(2) + rng.integers(0, 2, n).astype(np.uint64)
    return words, regs, masks, free


def test_row_layout():
    assert (su.TABLE_ROW, su.PLACE_ROW, su.STORE_MASK_ROW, su.LOAD_MASK_ROW, su.ROWS) == (6, 22, 25, 28, 31)
    assert (su.MAX_NODES, su.MAX_FREE) == (24, 16)


def test_available_follows_the_compile_target():
    assert bool(_available()) == HAS_AVX512


@pytest.mark.parametrize("n", [1, 5, 8, 9, 15, 16, 17, 20, 23, 24])
def test_vector_update_equals_update3(n):
    rng = np.random.default_rng(n)
    for _ in range(40):
        f = int(rng.integers(1, min(n, su.MAX_FREE) + 1))
        words, regs, masks, free = _random_case(rng, n, f)
        a, b, rows, kernel_rows = _both(words, regs, masks, free, n)
        assert rows == su.ROWS and kernel_rows == (su.ROWS if HAS_AVX512 else 0)
        assert [int(w) for w in b] == [int(w) for w in a]
        inputs = np.setdiff1d(np.arange(n), free)
        assert [int(w) for w in b[inputs]] == [int(w) for w in words[inputs]]  # the inputs' words untouched


@pytest.mark.parametrize(("n", "f"), [(25, 10), (30, 16), (24, 17), (20, 17)])
def test_no_rows_beyond_24_nodes_or_16_free_nodes(n, f):
    rng = np.random.default_rng(n + f)
    words, regs, masks, free = _random_case(rng, n, f)
    a, b, rows, kernel_rows = _both(words, regs, masks, free, n)
    assert rows == 0 and kernel_rows == 0
    assert [int(w) for w in b] == [int(w) for w in words]  # (not updated: the kernels call update3 instead)


_KERNEL_CASE = (
    "from sim.coupling import Coupling; from sim.kernel import simulate; from sim.network import random_network\n"
    "from sim.reference import run_reference; from sim.task_config import TaskConfig; from sim.trials import make_trials\n"
    "c = Coupling(); task = TaskConfig(steps=80, n_claps=2, clap_range=(5, 30), start_state='random')\n"
    "ok = []\n"
    "for n in {sizes}:\n"
    "    net = random_network(n, 3, rng=n).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)\n"
    "    specs = make_trials(33, task, n, 4)\n"
    "    ok.append(run_reference(net, specs, coupling=c, task=task).equals(simulate(net, specs, coupling=c, task=task)))\n"
)


@pytest.mark.parametrize("n_nodes", [12, 20, 22, 28])
def test_kernel_equals_reference_with_and_without_the_vector_update(n_nodes):
    """12 and 20 nodes (7 and 15 free: the vector form where the CPU has AVX-512), 22 and 28 (17 and 23 free: update3)."""
    c = Coupling()
    task = TaskConfig(steps=80, n_claps=2, clap_range=(5, 30), start_state="random")
    net = random_network(n_nodes, 3, rng=n_nodes).with_roles(inputs=c.input_nodes, outputs=c.output_nodes)
    kn = kernel_network(net, c)
    kernel_rows = _both(np.zeros(n_nodes, dtype=np.uint64), kn.regs, pr.table_masks(kn.tables), kn.free, n_nodes)[3]
    assert kernel_rows == (su.ROWS if HAS_AVX512 and n_nodes <= 24 and kn.free.size <= 16 else 0)
    specs = make_trials(33, task, n_nodes, 4)
    ok = [run_reference(net, specs, coupling=c, task=task).equals(simulate(net, specs, coupling=c, task=task))]
    assert ok == [True]


def test_the_portable_kernel_equals_the_reference_on_every_machine():
    """The kernels' portable update (update3) where the vector one would run: a compile target without AVX-512.

    On a machine without AVX-512 that is this process's kernel; with AVX-512, a fresh process compiles for the
    host's features less AVX-512 (its own cache entries) and runs it.
    """
    sizes = [12, 20]
    if not HAS_AVX512:
        ns: dict = {}
        exec(_KERNEL_CASE.format(sizes=sizes), ns)
        assert ns["ok"] == [True, True]
        return
    import llvmlite.binding as ll

    portable = ",".join("-" + f[1:] if f[1:].startswith("avx512") else f for f in ll.get_host_cpu_features().flatten().split(","))
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CPU_NAME", "BNROBOTICS_VECTOR_WIDTH")}
    env["NUMBA_CPU_FEATURES"] = portable
    code = ("from sim.numba_setup import vector_target; assert not vector_target().avx512\n"
            + _KERNEL_CASE.format(sizes=sizes) + "print(ok)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-2] == "[True, True]"
