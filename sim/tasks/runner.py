"""The readable reference runner of the composed tasks: one trial at a time, one step at a time, in Python.

It calls the task's parts (:mod:`sim.tasks.parts`) as the plain Python functions they are; the compiled kernel
(:mod:`sim._kernels.composed`) inlines the same functions, and the two agree bit for bit (tests check it for
every built-in task).  Each step of a trial:

1. its perturbation, if this is the step (the heading turned), and whether it hears a clap (its phase moves on
   after a clap step);
2. ``sense`` at the pose: the input bits and readings (then ``noise`` with the trial's draw, in a noisy world);
3. the network's update with the input nodes clamped to the bits (:meth:`sim.network.BooleanNetwork.step`, or
   the update scheme's :func:`sim.update.scheme_step` with the trial's draws);
4. ``actuate`` of the output nodes' bits (times the trial's wheel-speed factors under actuator noise), the move
   of :func:`sim.world.move_cs` (exact arc, no walls), ``constrain``, ``score``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from logs.errors import ParameterError
from sim.network import BooleanNetwork
from sim.scoring import errors_from_sums
from sim.trace import SensorTrace
from sim.trials import TrialSpec, noise_arrays
from sim.update import scheme_step, trial_draws
from sim.world import heading_vector, move_cs, pivot_constants, turn

__all__ = ["run_reference"]


def _phase(claps: Sequence[int], t: int) -> tuple[int, bool]:
    """(phase of step ``t``: the number of claps before it, whether ``t`` is a clap step)."""
    before = sum(1 for c in claps if c < t)
    return before, any(c == t for c in claps)


def run_reference(task, net: BooleanNetwork, specs: Sequence[TrialSpec], *, update=None) -> SensorTrace:
    """Run every trial of ``specs`` of the composed ``task`` with the readable runner (see the module docstring)."""
    parts = task.parts()
    E = task.reference_elements()
    w, cp = task.world, task.coupling
    cp.check(net.n)
    inputs, outputs = cp.input_nodes, cp.output_nodes
    T, N, n, M, O, V = task.trials.steps, net.n, len(specs), len(inputs), len(outputs), parts.n_values
    states = np.zeros((n, T, N), dtype=np.uint8)
    pose = np.zeros((n, T, 3))
    bits_rec = np.zeros((n, T, M), dtype=np.uint8)
    values_rec = np.zeros((n, T, V))
    clap_rec = np.zeros((n, T), dtype=np.uint8)
    outs_rec = np.zeros((n, T, O), dtype=np.uint8)
    score = np.zeros((n, T))
    final = np.zeros((n, 3))
    batch = task.batch(specs, N, update)
    sums = np.zeros(batch.coef.shape)
    inf = float("inf")
    binary = task.score_dtype == "u1"
    for j, spec in enumerate(specs):
        spec.check(N, T)
        offset, factor = noise_arrays(spec.noise_seed, T, w)
        x, y, theta = spec.x, spec.y, spec.heading
        c, s = heading_vector(theta)
        state = np.array(spec.state0, dtype=bool)
        bits = np.zeros(max(M, 1), dtype=np.uint8)
        values = np.zeros(max(V, 8))
        outs = np.zeros(max(O, 2), dtype=np.uint8)
        draws = None if update is None or update.is_default else trial_draws(spec.noise_seed, T, N, update)
        for t in range(1, T + 1):
            if t == spec.perturb_step:
                theta = turn(theta, spec.perturb_angle)
                c, s = heading_vector(theta)
            phase, clap = _phase(spec.claps, t)
            pose[j, t - 1] = (x, y, theta)
            reading = float(parts.sense(x, y, c, s, t, clap, E, values, bits))
            if w.noisy and parts.noise is not None:
                parts.noise(int(offset[t - 1]), values, bits, E)
            bits_rec[j, t - 1] = bits[:M]
            values_rec[j, t - 1] = values[:V]
            clap_rec[j, t - 1] = clap
            clamped = dict(zip(inputs, (int(b) for b in bits[:M])))
            state = net.step(state, clamped) if draws is None else scheme_step(net, state, clamped, draws, t - 1)
            for k, node in enumerate(outputs):
                outs[k] = state[node]
            vl, vr = parts.actuate(outs, E)
            if w.actuator_noise > 0.0:
                vl, vr = vl * factor[t - 1][0], vr * factor[t - 1][1]
            pc = pivot_constants(vl, vr, w.dt, w.wheel_base) if vl != vr else (0.0, 0.0, 1.0, 0.0, 1.0, 0.0)
            nx, ny, theta, c, s = move_cs(x, y, theta, c, s, vl, vr, w.dt, *pc, -inf, inf)
            x1, y1, blocked = parts.constrain(x, y, nx, ny, E)
            st = float(parts.score(x, y, x1, y1, outs, reading, bits, bool(blocked), phase, E))
            if binary and st != 0.0 and st != 1.0:
                raise ParameterError(f"The task {task.NAME!r} stores its scores as 0/1 (score_dtype 'u1'), but its score part "
                                     f"gave {st!r} at step {t} of trial {j}; give the task a score_dtype of '<f8'.")
            if st > 1.0 and task.SCORES_AT_MOST_ONE:
                raise ParameterError(f"The task {task.NAME!r} says its scores are at most 1 (SCORES_AT_MOST_ONE, early "
                                     f"rejection's assumption), but its score part gave {st!r} at step {t} of trial {j}; "
                                     f"set SCORES_AT_MOST_ONE = False.")
            x, y = x1, y1
            states[j, t - 1] = state
            outs_rec[j, t - 1] = outs[:O]
            score[j, t - 1] = st
            sums[j, phase] += st
        final[j] = (x, y, theta)
    left = np.ascontiguousarray(outs_rec[..., 0]) if O else np.zeros((n, T), dtype=np.uint8)
    right = np.ascontiguousarray(outs_rec[..., 1]) if O > 1 else np.zeros((n, T), dtype=np.uint8)
    return SensorTrace(states, pose, np.zeros((n, T), dtype=np.uint8), clap_rec, left, right, score, final,
                       errors_from_sums(sums, batch.coef), bits_rec, values_rec if V else None)
