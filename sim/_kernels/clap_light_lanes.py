"""The paper's task's lane stages: :mod:`sim.tasks.clap_light`'s ``sense`` (with ``noise``) and its actuators, move,
walls and score for the 64 lanes of a block at once, in the SIMD loops of :mod:`sim._kernels.primitives`.

The composed kernel (:mod:`sim._kernels.composed`) calls them in place of its per-lane loops; they give what the
parts give, bit for bit (tests check it), at the speed of loops written for vectors.
"""

from __future__ import annotations

from sim._kernels.primitives import code_words, lane_codes, lane_moves, lane_sectors, light_words, sense as shifted

__all__ = ["sense_lanes", "move_lanes"]


def sense_lanes(xs, ys, cs, sn, m, t, snd, E, inputs, words, reading, vals, lbits, scratch, wscratch, tr, sel, c0, noisy):
    """:func:`sim.tasks.clap_light.sense` (and ``noise``) of every lane at once: the sectors' codes in one SIMD loop
    (noiseless; with noise the sectors, shifted by the trial's draws, then coded), their bit planes as words.  (The
    sectors are not kept in ``vals``: the trace decodes them from the recorded light bits, and a store loop here,
    even under a branch, cost the kernel 5 %.)"""
    if noisy is not None:
        lane_sectors(xs, ys, cs, sn, m, E, scratch)
        for j in range(m):
            scratch[j] = shifted(scratch[j], tr.sector_offset[sel[c0 + j], t - 1])
        light_words(scratch, m, E.cv, wscratch)
    else:
        lane_codes(xs, ys, cs, sn, m, E, E.nib, scratch)
        code_words(scratch, m, wscratch)
    words[inputs[0]] = snd
    for b in range(4):
        words[inputs[1 + b]] = wscratch[b]


def move_lanes(xs, ys, ths, cs, sn, m, words, outputs, E, P, tr, sel, c0, t, ph, par, reading, lbits, outs, sc):
    """The two wheels, the move, the walls and :func:`sim.tasks.clap_light.score` of every lane at once (noiseless: one
    SIMD loop; the score needs only the phase's parity ``par``)."""
    lane_moves(xs, ys, ths, cs, sn, words[outputs[0]], words[outputs[1]], m, E, par, sc)
