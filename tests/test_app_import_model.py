"""The editor's import asks for the model (PMX/PMD) a VMD was made for, through the Prompter:
answered, every VMD is read on that model's rig; skipped, on the standard MMD skeleton."""
from __future__ import annotations

import os

import numpy as np
import pytest

from test_app_support import home  # noqa: F401  (sets QT_QPA_PLATFORM)
from test_library_vmd_model import _error, _manifest_models, made_for_a_model  # noqa: F401 (fixture)

from app.document import DocumentController
from app.prompter import Prompter  # noqa: E402
from engine.formats.takes import load_canonical  # noqa: E402


@pytest.fixture
def doc(qapp, home):  # noqa: F811
    d = DocumentController(Prompter())
    d.asked = []
    yield d
    d.jobs.cancel_all()
    d.wait_idle(60)
    d.close()


def _answer(doc, model):
    def locate(kind, missing):
        doc.asked.append(kind)
        return None if model is None else str(model)

    doc.prompter.locate_hook = locate


def test_the_model_asked_for_on_import_reads_the_vmd_on_its_rig(doc, made_for_a_model):  # noqa: F811
    d, bvh, model, vmd = made_for_a_model
    _answer(doc, model)
    doc.import_bvh([str(vmd)])
    assert doc.wait_idle(300) and doc.prompter.errors == [], doc.prompter.errors
    assert doc.asked == ["model"]
    lib = doc.model.library
    assert _error(lib, load_canonical(bvh)).max() < 0.001
    assert _manifest_models(lib.path) == [os.path.abspath(model)]


def test_skipping_the_model_reads_the_vmd_on_the_standard_skeleton(doc, made_for_a_model):  # noqa: F811
    d, bvh, model, vmd = made_for_a_model
    _answer(doc, None)
    infos = []
    doc.prompter.info = infos.append
    doc.import_bvh([str(d)])  # a folder holding the VMD (and the dance's BVH)
    assert doc.wait_idle(300) and doc.prompter.errors == [], doc.prompter.errors
    assert doc.asked == ["model"]
    assert any("standard MMD skeleton" in i for i in infos), infos
    lib = doc.model.library
    take = next(t for t in lib.takes if t.path.endswith(".vmd"))
    got, original = lib.take_motion(take.id), load_canonical(bvh)
    n = min(got.n_frames, original.n_frames)
    assert np.median(np.linalg.norm(got.world_positions()[:n] - original.world_positions()[:n], axis=-1)) > 0.005
    assert _manifest_models(lib.path) == [None, None]


def test_a_bvh_alone_is_imported_without_asking_for_a_model(doc, made_for_a_model):  # noqa: F811
    d, bvh, model, vmd = made_for_a_model
    _answer(doc, model)
    doc.import_bvh([str(bvh)])
    assert doc.wait_idle(300) and doc.prompter.errors == [], doc.prompter.errors
    assert doc.asked == [] and len(doc.model.library.takes) == 1


def test_the_window_asks_with_a_pmx_pmd_file_dialog_that_can_be_skipped(qapp, monkeypatch, tmp_path):
    from PySide6.QtWidgets import QFileDialog, QWidget

    from app.views.prompter import WindowPrompter

    seen = []

    def dialog(parent, title, start, filt):
        seen.append((title, start, filt))
        return "", ""  # Cancel

    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(dialog))
    w = QWidget()
    try:
        assert WindowPrompter(w).motion_model(str(tmp_path)) is None  # skipped: the standard skeleton
    finally:
        w.deleteLater()
    assert seen == [("Model (PMX/PMD) the motion was made for", str(tmp_path),
                     "MMD models (*.pmx *.pmd);;All files (*)")]
