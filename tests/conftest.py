"""Shared test settings.

Real data is read from one place: ``$FURITSUKE_DATA`` (default ``../shared/data``
next to the repository). Tests that need it use the ``data_dir`` fixture and
skip, saying why, when the folder is absent.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA_DIR = Path(os.environ.get("FURITSUKE_DATA", REPO.parent / "shared" / "data")).resolve()


def real_data_available() -> bool:
    return (DATA_DIR / "motions").is_dir() and (DATA_DIR / "music").is_dir()


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not real_data_available():
        pytest.skip(f"real data folder not found at {DATA_DIR} (set FURITSUKE_DATA to ../shared/data)")
    return DATA_DIR


@pytest.fixture(scope="session")
def motions_dir(data_dir) -> Path:
    return data_dir / "motions"


@pytest.fixture(scope="session")
def music_dir(data_dir) -> Path:
    return data_dir / "music"


@pytest.fixture(autouse=True, scope="session")
def _isolated_user_folders(tmp_path_factory):
    """Keep the suite out of the user's real cache and data folders (song cache, demo, settings)."""
    saved = {k: os.environ.get(k) for k in ("FURITSUKE_CACHE", "FURITSUKE_HOME")}
    base = tmp_path_factory.mktemp("user")
    os.environ.setdefault("FURITSUKE_CACHE", str(base / "cache"))
    os.environ.setdefault("FURITSUKE_HOME", str(base / "home"))
    yield
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
