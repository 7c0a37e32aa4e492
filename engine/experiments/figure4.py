"""The paper's §4.1 experiment, figure 4 (SPEC §4): page diversity against the number of searches."""
from __future__ import annotations

import numpy as np

from engine.search.session import FOCUSES, SearchSession
from engine.search.similarity import mean_pairwise_dissimilarity, similarity_matrix


def simulate_figure4(library, bar_intensities, *, sessions: int = 50, searches: int = 10, seed: int = 0,
                     rho: float = 0.5, page_size: int = 6, control: bool = True, progress=None,
                     measure: str = "eros", focus: str = "paper") -> dict:
    """The paper's §4.1 experiment with simulated creators (SPEC §4, figure 4).

    Each session picks a random bar (its normalised intensity from
    ``bar_intensities``) and a hidden random target segment. The target is
    excluded from the candidates (a creator has a move *in mind*, not
    necessarily one the library holds exactly; otherwise the target itself
    would soon be shown and marked). On every page the simulated creator marks
    good the candidate with the highest ``Sim`` to the target, then presses
    Search. Returns, per search count ``k = 0..searches``, eq. 9 (the mean
    pairwise ``D`` of the page's candidates) averaged over the sessions whose
    page had at least two candidates, and the mean ``Sim`` of the page to the
    target (how close the search came).

    For scale, ``random_page_dissimilarity`` is eq. 9 of random pages from the
    whole library; with ``control`` every session is also run for the same bar
    and target with a creator who marks nothing
    (``mean_dissimilarity_no_feedback``): what the exclusion of shown segments
    and the τ decay do on their own, without relevance feedback.

    ``measure`` and ``focus`` default to the paper's (Eros, τ ×19/20): this
    reproduces the paper. ``Sim``, ``D`` and the creator's choice all use
    ``measure``.
    """
    bar_intensities = np.asarray(bar_intensities, dtype=np.float64).reshape(-1)
    if len(bar_intensities) == 0:
        raise ValueError("the song has no bars")
    ids = np.asarray(library.ids, dtype=np.int64)
    if len(ids) < 2:
        raise ValueError("the library needs at least 2 segments")
    feats = library.features
    rng = np.random.default_rng(seed)
    K = searches + 1
    div, near = np.zeros(K), np.zeros(K)
    count, count_near = np.zeros(K, dtype=np.int64), np.zeros(K, dtype=np.int64)
    div_control, count_control = np.zeros(K), np.zeros(K, dtype=np.int64)

    def run(bar, target_row, feedback):
        s = SearchSession(library, bar_intensities[bar], rho=rho, page_size=page_size,
                          exclude=[int(ids[target_row])], measure=measure, focus=focus)
        page, best = s.first_page(), None
        for k in range(K):
            if k > 0:
                page = s.search(good=[best] if feedback and best is not None else [])
            rows = s.rows_of(page)
            sim_t = similarity_matrix(feats, rows, [target_row], measure)[:, 0] if len(rows) else None
            best = page[int(np.argmax(sim_t))] if len(rows) else None
            yield k, rows, sim_t

    for n in range(sessions):
        bar = int(rng.integers(len(bar_intensities)))
        target_row = int(rng.integers(len(ids)))
        for k, rows, sim_t in run(bar, target_row, feedback=True):
            if sim_t is not None:
                near[k] += float(sim_t.mean())
                count_near[k] += 1
            if len(rows) >= 2:
                div[k] += mean_pairwise_dissimilarity(feats, rows, measure)
                count[k] += 1
        if control:
            for k, rows, _ in run(bar, target_row, feedback=False):
                if len(rows) >= 2:
                    div_control[k] += mean_pairwise_dissimilarity(feats, rows, measure)
                    count_control[k] += 1
        if progress is not None:
            progress.update((n + 1) / sessions, f"session {n + 1}/{sessions}")
    n_page = min(page_size, len(ids))
    random_div = float(np.mean([mean_pairwise_dissimilarity(feats, rng.choice(len(ids), n_page, replace=False), measure)
                                for _ in range(200)])) if n_page >= 2 else float("nan")
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_div = div / count
        mean_near = near / count_near
        mean_control = div_control / count_control
    entries = []
    for k in range(K):
        e = {"k": k, "mean_dissimilarity": _num(mean_div[k]), "mean_target_similarity": _num(mean_near[k]),
             "sessions": int(count[k])}
        if control:
            e["mean_dissimilarity_no_feedback"] = _num(mean_control[k])
        entries.append(e)
    return {
        "experiment": "figure4",
        "searches": entries,
        "random_page_dissimilarity": _num(random_div),
        "settings": {"sessions": sessions, "searches": searches, "seed": seed, "rho": rho,
                     "page_size": page_size, "library_segments": int(len(ids)), "bars": int(len(bar_intensities)),
                     "measure": measure, "focus": focus, "tau_decay": FOCUSES[focus].tau_decay, "target": "random segment, excluded from candidates",
                     "user": "marks good the candidate with the highest Sim to the target",
                     "control": "same bars and targets, nothing marked" if control else None},
    }


def _num(x: float):
    return None if not np.isfinite(x) else round(float(x), 6)
