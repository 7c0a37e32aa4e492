"""The choice model's utility for a Good mark on one body part ("moves", docs/decisions/037).

A guided press is read as a choice (:mod:`engine.search.guided`): with ``x`` in
mind the creator picks ``g`` from the page with probability ∝ ``exp(u(x, g))``.
For whole-body marks ``u = β Sim``. For a mark on a part, the utility is

    u(x, s) = β (WHOLE_BODY_WEIGHT · Sim(x, s) − DISPLACEMENT_WEIGHT · d_P(x, s)),
    d_P(x, s) = |M t_x|² + |M t_s|² − 2 |M t_x| |M t_s| c_P(x, s),

``d_P`` the squared distance of the part's joint positions at the best shift
(``M`` the part's map, ``PART_POSITIONS``), read off the part's cosine ``c_P``
(:func:`engine.search.similarity._moves_part`: ``Sim_P = exp(−(1 − c_P) / PART_SIGMA)``)
and the rows' part lengths (:func:`engine.search.similarity.part_lengths`, once
per library): no pass over the library beyond the part's and the whole body's
columns a press already has.

*Why a distance, not the cosine*: the part's position vector is mostly the
torso's constant height above the hips, so a cosine barely turns for arms
raised along it (record 030), and its values crowd near 1, where ``β Sim``
says little. Fitted by maximum likelihood to the upper-body eye of
``experiment taste`` on the pages of its sessions (``bench/bench_part_choice.py``:
targets in takes of even id, seeds 0, 1, 3–5; 95,000 choices), the eye's choice
is predicted with negative log-likelihood 0.47 by ``β Sim_P`` at its best β (52;
0.66 at the β of 20 used before) and 0.38 by the distance and the whole body's
``Sim`` at the weights below (β = 20: 680 and 8, the likelihood's 656 and 8.4);
on the odd takes, held out, 0.48 against 0.39 (best weights 691 and 7). The
whole body's ``Sim`` enters weakly: a creator who judges the arms still sees
the rest. The same utility ranks "near" on the part's page
(:func:`engine.search.near_page.pick_near_page` reads only ranks).
"""
from __future__ import annotations

import numpy as np

from engine.search.similarity import PART_SIGMA

DISPLACEMENT_WEIGHT = 34.0  # × β: the distance d_P in the part lengths' units (a median pair: d_P ≈ 0.047)
WHOLE_BODY_WEIGHT = 0.4  # × β: the whole body's Sim, weakly


def part_displacement(sims_part, len_a, len_b) -> np.ndarray:
    """``d_P (A, B) float32``: the squared distance of the part's joint positions at the best
    shift, from the part's ``Sim (A, B)`` and the rows' part lengths ``len_a (A,)``, ``len_b (B,)``."""
    c = 1.0 + PART_SIGMA * np.log(np.maximum(np.asarray(sims_part, dtype=np.float32), np.float32(1e-30)))
    a = np.asarray(len_a, dtype=np.float32)[:, None]
    b = np.asarray(len_b, dtype=np.float32)[None, :]
    return np.maximum(a * a + b * b - 2.0 * a * b * c, 0.0).astype(np.float32)


def part_utility(sims_part, sims_whole, len_a, len_b, beta: float) -> np.ndarray:
    """``u (A, B) float32``, the choice model's utility of the module for rows ``a`` against
    options ``b``, less ``β · DISPLACEMENT_WEIGHT · |M t_a|²``: a term constant along each row,
    which neither a choice among options nor a rank of them reads, so it is not computed.
    ``sims_part``, ``sims_whole (A, B)`` the part's and the whole body's ``Sim``, ``len_a``,
    ``len_b`` the rows' part lengths, ``beta`` the Focus's sharpness.

    In place on one ``(A, B)`` array (a press computes it for the whole library against
    the page's options): ``2 w L_a L_b c − w L_b² + v Sim``, with ``c`` from ``Sim_P``."""
    w, v = np.float32(beta * DISPLACEMENT_WEIGHT), np.float32(beta * WHOLE_BODY_WEIGHT)
    lb = np.asarray(len_b, dtype=np.float32)
    u = np.maximum(np.asarray(sims_part, dtype=np.float32), np.float32(1e-30))
    np.log(u, out=u)
    u *= np.float32(PART_SIGMA)
    u += np.float32(1.0)  # c, the part's cosine at the best shift
    u *= np.asarray(len_a, dtype=np.float32)[:, None]
    u *= (2.0 * w * lb)[None, :]
    u -= (w * lb * lb)[None, :]
    u += v * np.asarray(sims_whole, dtype=np.float32)
    return u
