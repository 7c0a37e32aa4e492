"""Issue 26: a group made and edited from the command line is one the editor opens as it was made
(pytest-qt, on the built-in demo's library and song): its dancers, modes, keyframes, contacts,
hold on spot and stage channel, staged on opening with every dancer on its saved moves."""
from __future__ import annotations

import json

from test_app_support import demo_paths, home  # noqa: F401

from engine.cli import main  # noqa: E402
from engine.group.group import GroupDance  # noqa: E402
from test_app_dancers import demo_window  # noqa: E402,F401  (the demo in a shown window)


def test_the_editor_opens_a_group_the_command_line_made_and_edited(demo_window, tmp_path, capsys):  # noqa: F811
    paths = demo_paths()
    path = tmp_path / "quartet.furitsuke"
    assert main(["generate", "--db", str(paths.library_path), "--song", str(paths.song_path), "--out", str(path),
                 "--names", "Aoi,Ren,Sora,Mio", "--formation", "v", "--mode", "unison@4-11",
                 "--mode", "canon:2@12-15/Ren,Aoi,Sora,Mio", "--formation", "circle@8",
                 "--travel-counts", "8@8", "--contact", "Aoi,Ren"]) == 0
    assert main(["group", str(path), "--mode", "mirror@16-19/Sora,Mio*", "--hold-on-spot",
                 "--stage-channel", "center"]) == 0
    capsys.readouterr()
    saved = json.loads(path.read_text())
    win = demo_window
    m = win.model
    win.document.open_project(str(path))
    assert win.wait_idle(300) and win.errors == []
    assert m.dancer_names() == ["Aoi", "Ren", "Sora", "Mio"]
    assert m.group == saved["group"]
    assert m.group["hold_on_spot"] and m.group["stage_channel"] == "center" and m.group["contacts"] == [[0, 1]]
    assert {(s["mode"], s["first"], s["last"], s["leader"]) for s in m.group["modes"]} == {
        ("unison", 4, 11, 0), ("canon", 12, 15, 1), ("mirror", 16, 19, 2)}
    assert isinstance(m.staged, GroupDance) and len(win.viewport.companions) == 3
    assert [[int(s) for s in x.dance.assignments] for x in m.staged.dancers] == \
        [e["dance"]["assignments"] for e in saved["dancers"]]
    assert [f.bar for f in m.staged.formations][:2] == [0, 8]
