"""The move map (issue 25 item 1): layout time and memory, neighbour agreement, new takes placed, and
the panel's pan/zoom frame rate.

    python bench/bench_move_map.py [--size 100000] [--queries 300] [--db LIB.sqlite] [--no-fps]
        [--relayout] [--umap] [--no-new-takes] [--new-share 0.05] [--split S] [--transform] [--update-only]
        [--seed N] [--screenshot PNG]

Libraries (the "moves" signatures and the loudness are all a map reads):

- ``shared``: the library ``--db`` names (the shared takes imported), when given;
- ``varied N``: ``N`` signatures grown from a small library's, as a large library of
  variations of the same moves would be: each a move of the small library blended
  with up to half of one of its 8 nearest, its movement (the harmonics) scaled by
  0.7–1.3, shifted in time by up to ¼ beat, plus a little noise (σ 0.01 per
  dimension), unit length. The small library is ``--db``'s, else 400 signatures
  clustered like ``bench/bench_search.py``'s (300 centres).

Reported: the layout's time (wall and the process's CPU seconds: the machine may be shared)
and the process's peak memory and its growth during the layout (``ru_maxrss``); the
*neighbour agreement* (the share of each of ``--queries`` points' 10 nearest points on
the map that are among its 10 nearest moves under the exact ``Sim``) of the map, of
the first two principal axes, of a random layout (and of UMAP with ``--umap``, when
umap-learn is installed) and the bytes the map takes stored in a library; then *new takes*:
the last 5% (``--new-share``) of the library's takes left out (``--split S``: that share drawn
at random, seed ``S``), the rest laid out (its CPU seconds and traced peak memory), and the map
updated as ``update_map`` does (``map_update.refined_update``: the lists grown, the new points
placed from them and refined with the old ones whose lists changed; records 039 and 045): its
CPU seconds, their share of the old takes' layout, and traced peak memory (numpy's
allocations, ``tracemalloc``), the agreement of the new points placed, updated, laid out whole
and laid out at random, of the whole map placed, updated and laid out whole, the new rows'
lists' share of their exact 10 nearest, and how far the old points moved (share moved;
median, 90th percentile and largest move as a share of the map's size). ``--transform``:
record 039's update beside it on the same old layout (openTSNE's ``transform`` placing, then
the same lists and last step): its CPU seconds and agreement. ``--update-only``: the varied library's new
takes only (no whole layout of it). With ``--relayout`` the whole map laid out again from those positions (what happens
beyond ``RELAYOUT_SHARE``) and how far the old points then moved (median, as a share
of the map's size). Last, under Xvfb, the Move Map panel with every point drawn:
frames per second while panning and while zooming (target ≥ 30).
"""
from __future__ import annotations

import argparse
import resource
import sys
import time
import tracemalloc
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from engine.library.signatures import TRAJ_DIM, TRAJ_HARMONICS, TRAJ_POSE_DIM, TRAJ_SAMPLES  # noqa: E402
from engine.search import move_map as mm  # noqa: E402
from engine.search.map_update import (OLD_REACH, carried_lists, grown_neighbours, placed_from_lists,  # noqa: E402
                                      refined_update)
from engine.search.map_neighbours import (exact_neighbours, neighbour_agreement, projected_signatures,  # noqa: E402
                                          sim_neighbours)


def clustered_signatures(n: int = 400, seed: int = 0, moves: int = 300) -> np.ndarray:
    """Unit signatures around ``moves`` centres (as ``bench/bench_search.py`` makes them)."""
    rng = np.random.default_rng(seed)
    centres = rng.normal(size=(moves, TRAJ_DIM))
    t = centres[rng.integers(moves, size=n)] + 0.6 * rng.normal(size=(n, TRAJ_DIM))
    return (t / np.linalg.norm(t, axis=1, keepdims=True)).astype(np.float32)


def varied_library(base_traj, n: int, seed: int = 0, take_size: int = 20) -> SimpleNamespace:
    """``n`` variations of ``base_traj``'s moves (the module docstring), in takes of ``take_size``."""
    rng = np.random.default_rng(seed)
    B = np.asarray(base_traj, np.float32)
    nb, _ = sim_neighbours(SimpleNamespace(traj=B), 8)
    P, H = TRAJ_POSE_DIM, TRAJ_HARMONICS
    traj = np.empty((n, TRAJ_DIM), np.float32)
    base_of = np.empty(n, np.int64)  # the small library's move each one varies
    for a in range(0, n, 20000):
        m = min(n, a + 20000) - a
        i = rng.integers(len(B), size=m)
        base_of[a:a + m] = i
        j = nb[i, rng.integers(nb.shape[1], size=m)]
        w = rng.uniform(0, 0.5, size=(m, 1)).astype(np.float32)
        t = (1 - w) * B[i] + w * B[j]
        t[:, P:] *= rng.uniform(0.7, 1.3, size=(m, 1)).astype(np.float32)
        ang = 2 * np.pi * np.arange(1, H + 1)[None, :] * rng.uniform(-1, 1, size=m)[:, None] / TRAJ_SAMPLES
        h = t[:, P:].reshape(m, H, 2, P)
        c, s = np.cos(ang)[..., None].astype(np.float32), np.sin(ang)[..., None].astype(np.float32)
        re, im = h[:, :, 0].copy(), h[:, :, 1].copy()
        h[:, :, 0], h[:, :, 1] = re * c - im * s, re * s + im * c
        t[:, P:] = h.reshape(m, -1)
        t += 0.01 * rng.normal(size=t.shape).astype(np.float32)
        traj[a:a + m] = t / np.linalg.norm(t, axis=1, keepdims=True)
    intensity = np.argsort(np.argsort(rng.random(n))) / max(n - 1, 1)
    return SimpleNamespace(traj=traj, intensity_norm=intensity, mirror_row=np.full(n, -1, np.int64),
                           take=np.arange(n) // take_size, base=base_of)


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def measure(name: str, feats, queries: int, umap: bool, relayout: bool, new_takes: bool = True, seed: int = 0,
            new_share: float = 0.05, whole: bool = True, split: int | None = None, transform: bool = False):
    """``(figures, the map)`` of one library (``whole=False``: only the new takes' update, on a
    layout of the old takes; the map returned is the updated one)."""
    N = len(feats.traj)
    rows = np.sort(np.random.default_rng(seed).choice(N, min(queries, N), replace=False))
    t = time.perf_counter()
    truth = exact_neighbours(feats, rows)
    t_truth = time.perf_counter() - t
    if not whole:
        out = {"library": name, "segments": N, "truth_s": round(t_truth, 1)}
        out["random"] = round(neighbour_agreement(np.random.default_rng(1).random((N, 2)), truth, rows), 3)
        out.update(_new_takes(feats, truth, rows, None, relayout, seed, new_share, split, transform))
        return out, out.pop("_map")
    before = _peak_mb()
    t, cpu = time.perf_counter(), time.process_time()
    tracemalloc.start()
    xy, lists, sims = mm.laid_out(feats, seed=seed)
    traced = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    t_layout, cpu_layout = time.perf_counter() - t, time.process_time() - cpu
    out = {"library": name, "segments": N, "layout_s": round(t_layout, 1), "layout_cpu_s": round(cpu_layout, 1),
           "peak_growth_mb": round(_peak_mb() - before), "peak_mb": round(_peak_mb()), "layout_traced_peak_mb": round(traced),
           "truth_s": round(t_truth, 1), **stored_size(xy, lists, sims),
           "agreement": round(neighbour_agreement(xy, truth, rows), 3),
           "pca": round(neighbour_agreement(projected_signatures(feats.traj, 2)[0], truth, rows), 3),
           "random": round(neighbour_agreement(np.random.default_rng(1).random((N, 2)), truth, rows), 3)}
    if umap:
        out["umap"] = round(_umap_agreement(feats, truth, rows, seed), 3)
    if new_takes:
        out.update(_new_takes(feats, truth, rows, xy, relayout, seed, new_share, split, transform))
        out.pop("_map")
    return out, xy


def _umap_agreement(feats, truth, rows, seed) -> float:
    import umap

    idx, sim = sim_neighbours(feats, 30)
    ii = np.concatenate([np.arange(len(idx))[:, None], idx], axis=1)
    dd = np.concatenate([np.zeros((len(idx), 1)), 1.0 - sim], axis=1)
    xy = umap.UMAP(n_neighbors=ii.shape[1], precomputed_knn=(ii, dd, None), random_state=seed,
                   metric="cosine").fit_transform(feats.traj)
    return neighbour_agreement(xy, truth, rows)


def _new_takes(feats, truth, rows, xy_full, relayout: bool, seed: int, share: float = 0.05,
               split: int | None = None, transform: bool = False) -> dict:
    take = np.asarray(feats.take)
    takes = np.unique(take)
    count = max(1, int(share * len(takes)))
    last = takes[-count:] if split is None else np.random.default_rng(split).choice(takes, count, replace=False)
    new = np.flatnonzero(np.isin(take, last))
    old = np.flatnonzero(~np.isin(take, last))
    cpu = time.process_time()
    tracemalloc.start()
    xy_old, lists_old, sims_old = mm.laid_out(SimpleNamespace(traj=feats.traj[old]), seed=seed)
    old_traced = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    cpu_old = time.process_time() - cpu
    at = np.full(len(feats.traj), -1, np.int64)
    at[old] = np.arange(len(old))
    start = np.zeros((len(feats.traj), 2), np.float32)
    start[old] = xy_old
    t, cpu = time.perf_counter(), time.process_time()
    tracemalloc.start()
    grown, lists, sims, free = refined_update(feats, start, at, lists_old, sims_old, seed=seed)  # as update_map does
    update_peak = tracemalloc.get_traced_memory()[1] / 2 ** 20
    tracemalloc.stop()
    t_update, cpu_update = time.perf_counter() - t, time.process_time() - cpu
    full = placed_from_lists(feats, start, lists, sims, at < 0, seed=seed)  # the placing alone, for its figure
    q_new = new[np.linspace(0, len(new) - 1, min(len(new), len(rows))).astype(int)]
    truth_new = exact_neighbours(feats, q_new)
    size = np.ptp(xy_old, axis=0).max()
    moved = np.linalg.norm(grown[old] - xy_old, axis=1) / size
    out = {"new_segments": len(new), "old_layout_cpu_s": round(cpu_old, 1),
           "old_layout_traced_peak_mb": round(old_traced),
           "update_s": round(t_update, 1), "update_cpu_s": round(cpu_update, 1),
           "update_share_of_layout": round(cpu_update / max(cpu_old, 1e-9), 3),
           "update_traced_peak_mb": round(update_peak),
           "placed_agreement": round(neighbour_agreement(full, truth_new, q_new), 3),
           "updated_agreement": round(neighbour_agreement(grown, truth_new, q_new), 3),
           "placed_if_laid_out_whole": None if xy_full is None else round(neighbour_agreement(xy_full, truth_new, q_new), 3),
           "new_random": round(neighbour_agreement(np.random.default_rng(1).random(full.shape), truth_new, q_new), 3),
           "map_placed_agreement": round(neighbour_agreement(full, truth, rows), 3),
           "map_updated_agreement": round(neighbour_agreement(grown, truth, rows), 3),
           "map_if_laid_out_whole": None if xy_full is None else round(neighbour_agreement(xy_full, truth, rows), 3),
           "new_lists_recall": round(float(np.mean([len(set(a) & set(b)) / len(b)
                                                    for a, b in zip(lists[q_new], truth_new)])), 3),
           "old_free_share": round(float(free[old].mean()), 3), "old_moved_share": round(float((moved > 0).mean()), 3),
           "old_moved_median_of_moved": round(float(np.median(moved[moved > 0])) if (moved > 0).any() else 0.0, 4),
           "old_moved_p90_of_moved": round(float(np.quantile(moved[moved > 0], 0.9)) if (moved > 0).any() else 0.0, 4),
           "old_moved_max": round(float(moved.max()), 4), **stored_size(grown, lists, sims), "_map": grown}
    if transform:
        out.update(_by_transform(feats, xy_old, old, new, start, at, lists_old, sims_old, seed, truth_new, q_new))
    if relayout:
        full[old], full[new] = xy_old, mm.place_new(feats, xy_old, old, new)
        again = mm.lay_out(feats, init=full, seed=seed)
        # the new layout's scale is its own: compare after the best similarity transform (Procrustes)
        a, b = xy_old - xy_old.mean(0), again[old] - again[old].mean(0)
        u, s, vt = np.linalg.svd(b.T @ a)
        fit = (b @ (u @ vt)) * (s.sum() / (b ** 2).sum())
        out["relaid_old_moved_median"] = round(float(np.median(np.linalg.norm(fit - a, axis=1)) / size), 3)
        out["relaid_agreement"] = round(neighbour_agreement(again, truth, rows), 3)
    return out


def _by_transform(feats, xy_old, old, new, start, at, lists_old, sims_old, seed, truth_new, q_new) -> dict:
    """Record 039's update, measured beside it: the new points placed by openTSNE's transform
    (its own search for their nearest old moves), then the lists grown and the same last step."""
    from engine.search.map_refine import refined_layout

    cpu = time.process_time()
    full = start.copy()
    full[new] = mm.place_new(feats, xy_old, old, new)
    cpu_place = time.process_time() - cpu
    idx, sim = carried_lists(lists_old, sims_old, at)
    idx, sim, changed = grown_neighbours(feats, idx, sim)
    reach = np.where(at < 0, np.inf, OLD_REACH * np.ptp(full, axis=0).max())
    xy = refined_layout(full, idx, seed=seed, held=~(changed | (at < 0)), reach=reach)
    return {"transform_update_cpu_s": round(time.process_time() - cpu, 1), "transform_place_cpu_s": round(cpu_place, 1),
            "transform_placed_agreement": round(neighbour_agreement(full, truth_new, q_new), 3),
            "transform_updated_agreement": round(neighbour_agreement(xy, truth_new, q_new), 3)}


def stored_size(xy, lists, sims) -> dict:
    """Bytes the map takes in a library file (an empty library, the map stored in it)."""
    import tempfile

    from engine.library.store import Library

    with tempfile.TemporaryDirectory() as d:
        lib = Library.open(Path(d) / "size.sqlite")
        empty = (Path(d) / "size.sqlite").stat().st_size
        n = len(xy)
        mm.store_map(lib, mm.MoveMap(np.arange(1, n + 1), xy, "size", lists=lists, list_sims=sims))
        lib.close()
        return {"stored_mb": round(((Path(d) / "size.sqlite").stat().st_size - empty) / 2 ** 20, 1)}


def panel_fps(xy, seconds: float = 3.0, screenshot: Path | None = None, codes=None) -> dict:
    """Frames per second of the Move Map panel drawing every point of ``xy``, panning and zooming
    (``codes``: each point's colour, default one per 20 points); ``screenshot``: the panel saved there first."""
    from PySide6.QtWidgets import QApplication, QWidget

    app = QApplication.instance() or QApplication([])
    from app.models.move_map import MoveMapModel
    from app.models.project import ProjectModel
    from app.views.move_map_panel import MoveMapPanel
    from app.workers import JobManager

    model = ProjectModel()
    maps = MoveMapModel(model, JobManager())
    n = len(xy)
    maps.map = mm.MoveMap(np.arange(1, n + 1), np.asarray(xy, np.float32), "bench")
    codes = (np.arange(n) // 20) % 12 if codes is None else np.asarray(codes) % 12
    maps.colours = lambda kind: (codes, 12, [str(i) for i in range(12)])
    maps.ensure = lambda: None
    panel = MoveMapPanel(maps, model, view_factory=QWidget)
    panel.resize(900, 700)
    panel.show()
    maps.mapChanged.emit()
    for _ in range(5):
        app.processEvents()
    if screenshot is not None:
        panel.grab().save(str(screenshot))
    painted = []
    draw = panel.points.paint
    panel.points.paint = lambda *a: (painted.append(1), draw(*a))  # frames drawn, not steps asked for
    out = {}
    for what in ("pan", "zoom"):
        steps, t0 = 0, time.perf_counter()
        painted.clear()
        while time.perf_counter() - t0 < seconds:
            if what == "pan":
                panel.box.translateBy(x=float(np.ptp(xy[:, 0])) * 0.01 * (1 if steps % 100 < 50 else -1))
            else:
                f = 0.97 if steps % 60 < 30 else 1 / 0.97
                panel.box.scaleBy((f, f))
            app.processEvents()  # the view redraws once per step, as it does under a dragging hand
            steps += 1
        out[f"{what}_fps"] = round(len(painted) / (time.perf_counter() - t0), 1)
        out[f"{what}_steps"] = steps
    panel.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=100_000)
    ap.add_argument("--queries", type=int, default=300)
    ap.add_argument("--db", type=Path, help="a library (e.g. the shared takes imported): measured, and grown")
    ap.add_argument("--no-fps", action="store_true")
    ap.add_argument("--relayout", action="store_true")
    ap.add_argument("--umap", action="store_true")
    ap.add_argument("--no-new-takes", action="store_true", help="skip the new-takes part (a second layout)")
    ap.add_argument("--update-only", action="store_true",
                    help="the varied library: only the new takes' update on a layout of the old ones (no whole layout)")
    ap.add_argument("--new-share", type=float, default=0.05, help="the share of the takes (the last ones) added as new")
    ap.add_argument("--split", type=int, help="the new takes drawn at random with this seed (default: the last ones)")
    ap.add_argument("--transform", action="store_true",
                    help="also record 039's update (openTSNE's transform placing), on the same old layout")
    ap.add_argument("--seed", type=int, default=0, help="the varied library's seed (another seed: another library)")
    ap.add_argument("--screenshot", type=Path, help="save the panel showing the large library's map here (PNG)")
    args = ap.parse_args(argv)
    try:
        import openTSNE  # noqa: F401
        print("t-SNE: openTSNE")
    except ImportError:
        print("t-SNE: scikit-learn (openTSNE is not installed)")
    base = clustered_signatures()
    if args.db is not None:
        from engine.library.store import Library

        lib = Library.open(args.db)
        f = lib.features
        shared = SimpleNamespace(traj=np.asarray(f.traj), intensity_norm=f.intensity_norm, take=np.asarray(f.take))
        print(measure("shared", shared, args.queries, args.umap, args.relayout, new_share=args.new_share,
                      split=args.split, transform=args.transform)[0], flush=True)
        if args.size <= 0:
            return 0
        base = shared.traj
    big = varied_library(base, args.size, seed=args.seed)
    res, xy = measure(f"varied {args.size} seed {args.seed}", big, args.queries, args.umap, args.relayout,
                      not args.no_new_takes, new_share=args.new_share, whole=not args.update_only, split=args.split,
                      transform=args.transform)
    print(res, flush=True)
    if not args.no_fps:
        print(panel_fps(xy, screenshot=args.screenshot, codes=big.base), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
