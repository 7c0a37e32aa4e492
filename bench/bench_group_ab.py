"""Two checkouts' group cost in one process, timed in turn: is a change faster, on a busy machine?

``bench_group.py`` run once per checkout compares ratios measured minutes apart, and a shared
machine's load moves one run's ratio by up to 1.5×. This loads both checkouts' ``engine`` in one
process (each copied into a temporary folder as its own package, its absolute imports renamed),
and times, in turn for each, one dancer (``compose.generate``) and the group (``generate_group``)
on the same 3-minute 120 BPM grid as ``bench_group.py``, ``--runs`` times; each figure is the least
of its runs (CPU seconds; the wall seconds after them, each the least of the same runs).

    python bench/bench_group_ab.py --db LIB.sqlite --base OTHER_CHECKOUT [--runs 7] [--dancers 6]
        [--modes own unison mirror canon:2]
"""
from __future__ import annotations

import argparse
import importlib
import re
import shutil
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.bench_group import changing_formations, cpu_wall, grid_song  # noqa: E402

_IMPORT = re.compile(r"\b(from|import) engine(?=[. ])")
_DOTTED = re.compile(r"([\"'])engine\.")


def load_engine(root: Path, name: str, into: Path):
    """``root``'s ``engine`` package imported as ``name`` (a copy in ``into``): ``(compose, group, store)``."""
    dst = into / name
    shutil.copytree(root / "engine", dst, ignore=shutil.ignore_patterns("__pycache__"))
    for py in dst.rglob("*.py"):
        text = py.read_text(encoding="utf-8")
        py.write_text(_DOTTED.sub(rf"\1{name}.", _IMPORT.sub(rf"\1 {name}", text)), encoding="utf-8")
    return tuple(importlib.import_module(f"{name}.{m}") for m in ("dance.compose", "group.group", "library.store"))


def leaks(name: str) -> list[str]:
    """The names in package ``name``'s modules bound to the plain ``engine`` (an import not renamed)."""
    out = []
    for mod_name, mod in list(sys.modules.items()):
        if mod is None or not (mod_name == name or mod_name.startswith(name + ".")):
            continue
        for attr, value in vars(mod).items():
            home = value.__name__ if isinstance(value, type(sys)) else getattr(value, "__module__", None)
            if isinstance(home, str) and (home == "engine" or home.startswith("engine.")):
                out.append(f"{mod_name}.{attr}")
    return out




def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True)
    ap.add_argument("--base", required=True, help="the other checkout's root folder")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--dancers", type=int, default=6)
    ap.add_argument("--every", type=int, default=8, help="bars between formation changes (reversed rows)")
    ap.add_argument("--modes", nargs="+", default=["own", "unison", "mirror", "canon:2"])
    a = ap.parse_args(argv)
    song = grid_song(3.0)
    with tempfile.TemporaryDirectory() as tmp:
        sys.path.insert(0, tmp)
        sides = {}
        for label, root in (("base", Path(a.base).resolve()), ("this", Path(__file__).resolve().parents[1])):
            compose, group, store = load_engine(root, f"engine_ab_{label}", Path(tmp))
            lib = store.Library.open(a.db)
            compose.generate(lib, song, {})  # the library's arrays loaded once, as in the editor
            sides[label] = (compose, group, lib)
        bad = [x for label in sides for x in leaks(f"engine_ab_{label}")]
        assert not bad, f"imports not renamed: {bad[:5]}"
        for changes in (False, True):
            forms = changing_formations("line", a.dancers, len(song.bar_beats), a.every if changes else 10 ** 6)
            how = f"the line reversed every {a.every} bars" if changes else "one line"
            for mode in a.modes:
                best = {label: [float("inf")] * 4 for label in sides}  # one's CPU, wall; the group's CPU, wall
                for _ in range(a.runs):
                    for label, (compose, group, lib) in sides.items():
                        one = cpu_wall(lambda: compose.generate(lib, song, {}))
                        many = cpu_wall(lambda: group.generate_group(lib, song, a.dancers, formations=forms, mode=mode))
                        best[label] = [min(b, t) for b, t in zip(best[label], one + many)]
                print(f"{a.dancers} dancers, {mode}, {how}: " + "; ".join(
                    f"{label} one {s:.3f} s, group {g:.3f} s, {g / s:.2f}× (wall {sw:.3f} s, {gw:.3f} s, {gw / sw:.2f}×)"
                    for label, (s, sw, g, gw) in best.items()), flush=True)
        for _, _, lib in sides.values():
            lib.close()


if __name__ == "__main__":
    main()
