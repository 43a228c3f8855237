"""The composed tasks (sim.tasks.composed): for every one, the compiled kernel equals the readable runner bit for bit
(random networks and roles, noise, perturbation, every update scheme, across the 64-trial word), the read-set
shortcut and early rejection are exact; the paper's task and the obstacles task record what their former kernels
recorded; a task written
in a file of its own compiles, is cached by its code, and its faults are named."""

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from logs.errors import ParameterError
from sim.network import random_network
from sim.tasks import ComposedTask, Parts, get_task, task_names
from sim.tasks.parts import compile_part, part_digest
from sim.update import UpdateScheme
from sim.world import WorldConfig

COMPOSED = [n for n in task_names() if isinstance(get_task(n), ComposedTask)]
DATA = Path(__file__).resolve().parents[2] / "data"


def small(name, steps=120, **trials):
    t = get_task(name)
    if t.trials.n_claps and "clap_range" not in trials:  # (the paper's claps, within the shorter trials)
        trials["clap_range"] = (steps // 3, 2 * steps // 3)
    return t.with_trials(t.trials.replace(steps=steps, **trials))


def test_every_built_in_task_is_composed():
    assert COMPOSED == ["clap-light", "obstacles", "phototaxis-obstacles"]


# ----------------------------------------------------------------------------- kernel = reference, for every task
@pytest.mark.parametrize("name", COMPOSED)
@pytest.mark.parametrize("seed", range(4))
def test_kernel_equals_reference_random_networks(name, seed):
    g = np.random.default_rng(seed)
    t = small(name, 100, perturb=bool(seed % 2), start_state="random" if seed == 2 else "zeros")
    if seed % 2:
        t = t.replace(world=WorldConfig(actuator_noise=0.2))
    m = len(t.coupling.input_nodes) + len(t.coupling.output_nodes)
    n_nodes = int(g.integers(m + 1, 24))
    if seed == 3:  # the roles on other nodes, in another order
        order = list(range(n_nodes))[::-1]
        rn = t.coupling.role_nodes()
        at, moved = 0, {}
        for role, nodes in rn.items():
            moved[role] = tuple(order[at:at + len(nodes)])
            at += len(nodes)
        t = t.replace(coupling=t.coupling.with_role_nodes(moved))
    net = random_network(n_nodes, int(g.integers(1, 5)), rng=seed)
    specs = t.make_trials(5, n_nodes, seed)
    ref, ker = t.reference(net, specs), t.simulate(net, specs)
    assert ref.equals(ker)
    if name != "clap-light":  # (the paper's trace records the sector and the sound instead)
        assert ker.sensors.shape == (5, 100, len(t.coupling.input_nodes))


@pytest.mark.parametrize("name", COMPOSED)
def test_kernel_equals_reference_across_the_64_trial_word(name):
    t = small(name, 30, perturb=True).replace(world=WorldConfig(actuator_noise=0.1))
    net = random_network(14, 3, rng=4)
    specs = t.make_trials(67, 14, 9)
    assert t.reference(net, specs).equals(t.simulate(net, specs))


@pytest.mark.parametrize("name", COMPOSED)
@pytest.mark.parametrize("scheme", ["noisy:0.05", "random-order", "random-node", "count:5", "random-order+flip:0.02"])
def test_kernel_equals_reference_under_update_schemes(name, scheme):
    u = UpdateScheme.parse(scheme)
    t = small(name, 60, perturb=True).replace(world=WorldConfig(actuator_noise=0.1))  # (the kernel the golden traces compile)
    net = random_network(16, 3, rng=7)
    specs = t.make_trials(4, 16, 3)
    ker = t.simulate(net, specs, update=u)
    assert t.reference(net, specs, update=u).equals(ker)
    assert not ker.equals(t.simulate(net, specs))


@pytest.mark.parametrize("name", COMPOSED)
def test_read_set_shortcut_and_early_rejection_are_exact(name):
    t = small(name, 120)
    net = random_network(16, 3, rng=2)
    specs = t.make_trials(8, 16, 2)
    kn, batch = t.kernel_network(net), t.batch(specs, 16)
    ev = t.evaluate(kn, batch, track_reads=True)
    assert np.array_equal(ev.errors, t.reference(net, specs).errors)
    unread = [(i, r) for i in kn.free for r in range(1 << kn.k[i]) if not ev.reads_any[i, r]]
    read = [(i, r) for i in kn.free for r in range(1 << kn.k[i]) if ev.reads_any[i, r]]
    assert unread and read
    for i, r in unread[:4]:
        assert np.array_equal(t.simulate(net.flipped(int(i), r), specs).errors, ev.errors)
    assert not t.evaluate(kn, batch, bound=ev.mean_error).rejected
    with pytest.raises(ParameterError, match="update draws are for 16 nodes; the network has 14"):
        t.evaluate(t.kernel_network(random_network(14, 3, rng=0)), t.batch(specs, 16, update=UpdateScheme.parse("random-order")))
    low = t.evaluate(kn, batch, bound=ev.mean_error - 0.05)
    assert low.rejected and low.errors is None and low.steps_simulated < batch.n * batch.steps
    some = np.array([1, 4, 6])
    part = t.evaluate(kn, batch, trials=some)
    assert part.errors is None and np.array_equal(part.sums[some], ev.sums[some]) and not part.sums[[0, 2, 3, 5, 7]].any()


def test_obstacles_records_what_its_former_kernel_recorded():
    """tests/data/obstacles_trace_v1.npz: the obstacles task's own kernel's traces, before the composed kernel."""
    want = np.load(DATA / "obstacles_trace_v1.npz")
    for key, objective, noise, scheme in (("proximity", "proximity", 0.0, None), ("binary_noisy", "binary", 0.1, None),
                                          ("random_order", "proximity", 0.1, "random-order")):
        t = get_task("obstacles").replace(objective=objective, world=WorldConfig(actuator_noise=noise))
        t = t.with_trials(t.trials.replace(steps=120, perturb=True))
        net = random_network(20, 3, rng=11, inputs=t.coupling.input_nodes, outputs=t.coupling.output_nodes)
        tr = t.simulate(net, t.make_trials(4, 20, 5), update=None if scheme is None else UpdateScheme.parse(scheme))
        for f in ("states", "pose", "left", "right", "score", "final_pose", "errors", "sensors"):
            assert np.array_equal(getattr(tr, f), want[f"{key}/{f}"]), (key, f)


def test_phototaxis_obstacles_hand_made_controller_beats_random_networks():
    from sim.tasks.phototaxis_obstacles import phototaxis_avoider

    t = get_task("phototaxis-obstacles")
    specs = t.make_trials(10, 8, 1)
    hand = t.simulate(phototaxis_avoider(), specs)
    assert hand.errors.mean() < 0.35
    rand = [t.simulate(random_network(8, 3, rng=s), specs).errors.mean() for s in range(3)]
    assert min(rand) > hand.errors.mean() + 0.1
    # the readings are recorded, and the bits are their thresholds on the front sensors
    assert hand.values.shape == (10, 1000, 8)
    front_left = np.maximum(hand.values[..., 7], hand.values[..., 6]) > t.arena.prox_threshold
    assert np.array_equal(hand.sensors[..., 4].astype(bool), front_left)


# ----------------------------------------------------------------------------- a task in a file of its own
TASK_FILE = '''
from dataclasses import dataclass, field
from typing import ClassVar
from sim.coupling import RoleCoupling
from sim.task_config import TaskConfig
from sim.tasks import ComposedTask, Parts, Sensor, arena_walls, binary_wheels

LIMIT = {limit}


class NorthCoupling(RoleCoupling):
    KIND = "north-{kind}"
    ROLES = (("north", 1, "input", "heading north"), ("left", 1, "output", "left wheel"), ("right", 1, "output", "right wheel"))


def near_limit(y):
    return y > LIMIT


def sense(x, y, c, s, t, clap, E, values, bits):
    bits[0] = 1 if s > 0.0 else 0
    values[0] = y
    return y


def score(x, y, nx, ny, outs, reading, bits, blocked, phase, E):
    return 1.0 if near_limit(ny) {op} ny > y else 0.0


@dataclass(frozen=True, kw_only=True)
class North(ComposedTask):
    NAME: ClassVar[str] = "north-{kind}"
    COUPLING: ClassVar[type] = NorthCoupling
    trials: TaskConfig = field(default_factory=lambda: TaskConfig(steps=50, n_claps=0))
    coupling: NorthCoupling = field(default_factory=NorthCoupling)

    @classmethod
    def default(cls):
        return cls()

    def sensors(self):
        return (Sensor("north", ("north",), 1, "1 when heading north"),)

    def score_doc(self):
        return "1 when moving north or beyond the limit"

    def parts(self):
        return Parts(sense=sense, actuate=binary_wheels, constrain=arena_walls, score=score, n_values=1)
'''


def _load(tmp_path, name, extra="", **kw):
    import importlib.util

    p = tmp_path / f"{name}.py"
    p.write_text(TASK_FILE.format(**{"limit": 0.8, "kind": name, "op": "or", **kw}) + extra)
    spec = importlib.util.spec_from_file_location(f"composed_test_{name}", p)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_a_task_in_its_own_file_runs_compiled_and_readable_alike(tmp_path):
    mod = _load(tmp_path, "a")
    t = mod.North()
    net = random_network(6, 2, rng=3)
    specs = t.make_trials(3, 6, 1)
    ker = t.simulate(net, specs)
    assert t.reference(net, specs).equals(ker)
    # the parts' own arithmetic: the score is 1 exactly when the move went north or ended beyond the limit
    y = np.concatenate([ker.pose[..., 1], ker.final_pose[:, None, 1]], axis=1)
    assert np.array_equal(ker.score, ((y[:, 1:] > y[:, :-1]) | (y[:, 1:] > 0.8)).astype(float))
    assert np.array_equal(ker.values[..., 0], ker.pose[..., 1])
    clear = np.abs(np.sin(ker.pose[..., 2])) > 1e-9  # (the kernel turns the heading vector, it does not recompute it)
    assert np.array_equal(ker.sensors[..., 0][clear], (np.sin(ker.pose[..., 2]) > 0).astype(np.uint8)[clear])


def test_the_kernel_digest_follows_the_code_of_every_part_and_helper(tmp_path):
    a = _load(tmp_path, "b").North()
    b = _load(tmp_path, "c").North()  # the same code in another module
    assert part_digest([a.parts().score]) == part_digest([a.parts().score])
    changed_constant = _load(tmp_path, "d", limit=0.7).North()
    changed_operator = _load(tmp_path, "e", op="and").North()
    digests = {part_digest([t.parts().score]) for t in (a, changed_constant, changed_operator)}
    assert len(digests) == 3
    # the same code in another file is the same kernel; another constant is another
    assert a.kernel_digest() == b.kernel_digest() and len({a.kernel_digest(), changed_constant.kernel_digest()}) == 2


def test_the_digest_is_the_same_in_another_process():
    code = "from sim.tasks import get_task; print(get_task('phototaxis-obstacles').kernel_digest())"
    out = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() for _ in range(2)}
    assert out == {get_task("phototaxis-obstacles").kernel_digest()}


def test_a_part_numba_cannot_compile_is_named(tmp_path):
    mod = _load(tmp_path, "f")
    src = textwrap.dedent('''
        import os

        def bad_sense(x, y, c, s, t, clap, E, values, bits):
            values[0] = len(os.getcwd())  # not in numba's nopython mode
            return y

        def text_sense(x, y, c, s, t, clap, E, values, bits):
            return "north"  # compiles alone, but the kernel stores a float

        def bad_noise(offset, values, bits, E):
            values[0] = len(os.getcwd())
    ''')
    (tmp_path / "bad.py").write_text(src)
    ns: dict = {}
    exec(compile(src, str(tmp_path / "bad.py"), "exec"), ns)

    class Bad(mod.North):
        def parts(self):
            p = super().parts()
            return Parts(sense=ns["bad_sense"], actuate=p.actuate, constrain=p.constrain, score=p.score, n_values=1)

    with pytest.raises(ParameterError, match=r"The task 'north-f' \(bad-task\.py\): its part 'sense' \(.*bad\.py:4\) does not "
                                             r"compile with numba: .*getcwd"):
        Bad().check_compiles("bad-task.py")

    class Noisy(mod.North):  # (a noiseless world's kernel never calls the noise part: it is compiled alone)
        def parts(self):
            return Parts(**{**super().parts().__dict__, "noise": ns["bad_noise"]})

    with pytest.raises(ParameterError, match=r"its part 'noise' \(.*bad\.py:11\) does not compile with numba: .*getcwd"):
        Noisy().check_compiles("noisy-task.py")

    class Text(mod.North):
        def parts(self):
            p = super().parts()
            return Parts(sense=ns["text_sense"], actuate=p.actuate, constrain=p.constrain, score=p.score, n_values=1)

    with pytest.raises(ParameterError, match=r"its parts compile alone but not in the kernel \(check what each returns: sense a float"):
        Text().check_compiles("text-task.py")
    mod.North().check_compiles()  # the good one passes


def test_parts_and_elements_are_checked():
    with pytest.raises(ParameterError, match="The task part 'sense' must be a plain Python function; got int"):
        Parts(sense=3, actuate=len, constrain=len, score=len)
    with pytest.raises(ParameterError, match="'n_values' parameter must be a non-negative int; got -1"):
        Parts(sense=small, actuate=small, constrain=small, score=small, n_values=-1)

    class Clash(type(get_task("obstacles"))):
        def element_values(self):
            return {"speed": 1.0}

    with pytest.raises(ParameterError, match=r"names elements \['speed'\] that the world already gives"):
        Clash().kernel_digest()

    class Text(type(get_task("obstacles"))):
        def element_values(self):
            return {"label": "left"}

    with pytest.raises(ParameterError, match="The element 'label' must be a number or an array of numbers; got str"):
        Text().kernel_digest()


def test_compile_part_compiles_the_functions_a_part_calls_by_name():
    from sim.tasks.phototaxis_obstacles import constrain

    fast = compile_part(constrain)
    E = get_task("phototaxis-obstacles").elements_record()
    for args in ((0.3, 0.3, 0.31, 0.3), (0.40, 0.5, 0.43, 0.5), (0.04, 0.5, 0.02, 0.5)):
        assert fast(*args, E) == constrain(*args, get_task("phototaxis-obstacles").reference_elements())


# ----------------------------------------------------------------------------- the paper's task through the parts
@pytest.mark.parametrize("sensor, actuator", [(0.0, 0.0), (0.2, 0.15)])
def test_the_paper_task_through_its_parts_records_what_its_reference_records(sensor, actuator):
    """``clap-light`` is composed from its parts: its kernel equals the paper's readable reference (written apart
    from the parts) and the parts' own readable runner, with sensor and actuator noise, across a 64-trial block."""
    from sim.reference import run_reference

    paper = get_task("clap-light")
    paper = paper.replace(world=WorldConfig(sensor_noise=sensor, actuator_noise=actuator),
                          trials=paper.trials.replace(steps=200, clap_range=(80, 120), start_state="random"))
    net = random_network(20, 3, rng=5)
    specs = paper.make_trials(70, 20, 4)  # more than one 64-trial block
    a = paper.simulate(net, specs)
    assert a.equals(run_reference(net, specs, coupling=paper.coupling, world=paper.world, task=paper.trials))
    assert paper.composed_reference(net, specs[:3]).equals(paper.simulate(net, specs[:3]))
    kn, batch = paper.kernel_network(net), paper.batch(specs, 20)
    ev = paper.evaluate(kn, batch, track_reads=True)
    assert np.array_equal(ev.errors, a.errors)
    bound = float(np.mean(ev.errors)) - 0.05
    rejected = paper.evaluate(kn, batch, bound=bound)
    assert rejected.rejected and rejected.steps_simulated < 70 * 200


def test_the_former_paper_kernel_of_the_bench_gives_the_same_errors():
    """The bench's frozen baseline (benchmarks.former_kernel) and the composed kernel agree, noiseless and noisy."""
    from benchmarks.former_kernel import former_evaluator

    for world in (WorldConfig(), WorldConfig(sensor_noise=0.2, actuator_noise=0.1)):
        paper = get_task("clap-light").replace(world=world)
        paper = paper.with_trials(paper.trials.replace(steps=150, clap_range=(50, 90)))
        net = random_network(20, 3, rng=8)
        kn, batch = paper.kernel_network(net), paper.batch(paper.make_trials(20, 20, 8), 20)
        sums, errors = former_evaluator(kn, batch, paper.coupling, paper.world)()
        ev = paper.evaluate(kn, batch)
        assert np.array_equal(sums, ev.sums) and np.array_equal(errors, ev.errors)


def test_kept_arguments_follow_a_network_edited_in_place():
    t = small("obstacles", 80)
    net = random_network(16, 3, rng=2)
    specs = t.make_trials(5, 16, 2)
    kn, batch = t.kernel_network(net), t.batch(specs, 16)
    first = t.evaluate(kn, batch)
    i = int(kn.free[0])
    kn.tables[i, : 1 << kn.k[i]] ^= 1  # every entry of one node flipped, in place
    again = t.evaluate(kn, batch)
    assert np.array_equal(again.errors, t.simulate(_flip_node(net, i), specs).errors)
    assert np.array_equal(first.errors, t.simulate(net, specs).errors)


def _flip_node(net, i):
    for r in range(1 << len(net.regulators[i])):
        net = net.flipped(i, r)
    return net


DOUBLED = """

def score2(x, y, nx, ny, outs, reading, bits, blocked, phase, E):
    return 2.0 * score(x, y, nx, ny, outs, reading, bits, blocked, phase, E)


@dataclass(frozen=True, kw_only=True)
class Doubled(North):
    @property
    def score_dtype(self):
        return "<f8"

    def parts(self):
        return Parts(sense=sense, actuate=binary_wheels, constrain=arena_walls, score=score2, n_values=1)


@dataclass(frozen=True, kw_only=True)
class Free(Doubled):
    SCORES_AT_MOST_ONE: ClassVar[bool] = False
"""


def test_a_task_whose_scores_exceed_one_says_so_and_designs_without_early_rejection(tmp_path):
    """Early rejection bounds a candidate's error by counting every step to come as a score of at most 1: a task whose
    score may exceed 1 must say so (the readable runner refuses it otherwise), and its design then simulates every
    candidate to the end."""
    from design.evaluator import EVALUATED, FlipEvaluator

    mod = _load(tmp_path, "twice", extra=DOUBLED)
    net = random_network(6, 2, rng=3)
    specs = mod.Doubled().make_trials(3, 6, 1)
    as_bits = type("AsBits", (mod.Doubled,), {"score_dtype": "u1"})
    with pytest.raises(ParameterError, match=r"stores its scores as 0/1 \(score_dtype 'u1'\), but its score part gave 2\.0"):
        as_bits().reference(net, specs)
    with pytest.raises(ParameterError, match=r"says its scores are at most 1 .* gave 2\.0 at step \d+ of trial 0; set "
                                             r"SCORES_AT_MOST_ONE = False"):
        mod.Doubled().reference(net, specs)
    free = mod.Free()
    assert free.shortcuts() == ("read sets", "partial re-simulation")
    assert mod.North().shortcuts() == ("read sets", "early rejection", "partial re-simulation")
    assert free.reference(net, specs).equals(free.simulate(net, specs))
    kn, batch = free.kernel_network(net), free.batch(specs, 6)
    ev = FlipEvaluator(kn, free.coupling, free.world, task=free)
    ev.set_batch(batch)
    i = int(kn.free[0])
    status, err = ev.propose_rewire(i, 0, int(kn.regs[i, 0]), threshold=-1.0)  # (a bound no error meets)
    assert status == EVALUATED and err == free.simulate(net, specs).errors.mean()  # never rejected early
