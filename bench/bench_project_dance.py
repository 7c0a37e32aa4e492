"""How far ``furitsuke export PROJECT`` is from the dance the editor shows for the same project.

    xvfb-run -a python bench/bench_project_dance.py [--repo DIR] [--project P.furitsuke] [--tempo]
                                                    [--edits JSON]

When ``--project`` does not exist yet it is made first, in the editor, as
tests/test_project_dance.py makes it: the built-in demo with a moved beat (bar 3
starts 80 ms later; ``--tempo`` adds a slower tempo from bar 6 on), a
non-default music weight, a search with marks on bar 4, a locked bar, then
Generate, saved. The project is then opened in the editor (which rebuilds its
dance) and read as the command line reads it (``engine.cli.export.load_dance``),
and the two motions are compared: frames, largest root-position and joint-position
differences (cm), largest quaternion-component difference, and whether they are
equal bit for bit.

``--edits '[{"op": "downbeat", "beat": 1}]'`` measures a copy of the project
(``P.edited.furitsuke`` beside it) whose beat grid has these edits instead
(``engine.music.beat_grid`` lists the ops); its saved dance is kept, so it must
still have the song's number of bars on that grid.

``--repo`` runs another checkout's ``app`` and ``engine`` (e.g. ``/work/main``) on the
same project file, to measure a reader before a change. The user folder is the
bench's own (``$FURITSUKE_HOME``, default ``furitsuke_bench_home`` in the temp folder),
so the demo it builds is shared between runs and the project's song and library
paths stay valid.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repo", default=str(REPO), help="the checkout whose app and engine are measured")
    p.add_argument("--project", default=None, help="the project (made when absent; default in the bench folder)")
    p.add_argument("--tempo", action="store_true", help="when making the project, add a tempo edit too")
    p.add_argument("--edits", default=None, metavar="JSON", help="measure a copy with these beat-grid edits")
    return p.parse_args()


def main() -> int:
    args = _args()
    sys.path.insert(0, str(Path(args.repo).resolve()))
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    home = Path(os.environ.setdefault("FURITSUKE_HOME", str(Path(tempfile.gettempdir()) / "furitsuke_bench_home")))
    project = Path(args.project or home / ("grid_edits_tempo.furitsuke" if args.tempo else "grid_edits.furitsuke"))

    import numpy as np
    from PySide6.QtWidgets import QApplication

    _qt = QApplication.instance() or QApplication([])  # kept alive until the windows are gone
    from app.views.main_window import MainWindow
    from engine.cli.export import load_dance
    from engine.motion.skeleton import forward_kinematics

    win = MainWindow(interactive=False)
    try:
        if not project.exists():
            sys.path.append(str(REPO / "tests"))
            from test_project_dance import _project_with_everything

            project.parent.mkdir(parents=True, exist_ok=True)
            _project_with_everything(win, project, ("move", "tempo") if args.tempo else ("move",))
            print(f"made {project}")
        if args.edits is not None:
            d = json.loads(project.read_text())
            d["grid"]["edits"] = json.loads(args.edits)
            project = project.with_suffix(".edited.furitsuke")
            project.write_text(json.dumps(d, indent=1))
        win.document.open_project(str(project))
        if not win.wait_idle(300) or win.model.dance is None or win.errors:
            print(f"the editor did not rebuild the dance: {win.errors}", file=sys.stderr)
            return 1
        editor = win.model.dance.motion
    finally:
        win.jobs.cancel_all()
        win.wait_idle(60)
        win.undo_stack.setClean()
        win.document.set_clean()
        win.close()
    cli = load_dance(str(project))
    print(f"code {Path(args.repo).resolve()}, project {project}")
    print(f"frames: editor {editor.n_frames}, command line {cli.n_frames}")
    if editor.n_frames != cli.n_frames:
        return 0
    pa, _ = forward_kinematics(editor.skeleton, editor.root_pos, editor.local_rot)
    pb, _ = forward_kinematics(cli.skeleton, cli.root_pos, cli.local_rot)
    root = np.linalg.norm(editor.root_pos - cli.root_pos, axis=-1).max() * 100
    joints = np.linalg.norm(pa - pb, axis=-1).max() * 100
    quat = np.abs(editor.local_rot - cli.local_rot).max()
    same = np.array_equal(editor.root_pos, cli.root_pos) and np.array_equal(editor.local_rot, cli.local_rot)
    print(f"root position: up to {root:.2f} cm apart; joints: up to {joints:.2f} cm; "
          f"quaternion components: up to {quat:.3g}; bit for bit: {'yes' if same else 'no'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
