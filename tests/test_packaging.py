"""Light checks of the installer recipe, CI script and README (no build here;
.ci/run builds and smoke-tests the real package)."""
from __future__ import annotations

import argparse
import ast
import configparser
import os
import re
import struct
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "packaging" / "furitsuke.spec"
SCRIPTS = [ROOT / "packaging" / "build.sh", ROOT / "packaging" / "build_deb.sh", ROOT / ".ci" / "run"]


def test_spec_parses_and_uses_only_portable_paths():
    tree = ast.parse(SPEC.read_text(encoding="utf-8"), filename=str(SPEC))
    strings = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]
    absolute = [s for s in strings if re.match(r"^(/usr|/opt|/lib|/home|/root|/etc|[A-Za-z]:\\)", s)]
    assert not absolute, f"platform-specific absolute paths in the spec: {absolute}"
    assert "furitsuke_main.py" in strings
    # The entry script and the folders the spec collects exist.
    assert (ROOT / "packaging" / "furitsuke_main.py").is_file()
    assert (ROOT / "app" / "resources" / "shaders").is_dir()  # the one resources folder, in the package
    called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    assert {"Analysis", "PYZ", "EXE", "COLLECT"} <= called  # a one-folder build
    # Qt modules we never use are excluded, and WebEngine in particular.
    assert "QtWebEngineCore" in strings and "Qt3DCore" in strings


def test_entry_script_runs_the_console_entry_point():
    src = (ROOT / "packaging" / "furitsuke_main.py").read_text(encoding="utf-8")
    assert "from app.launcher import entry" in src
    import app.launcher

    assert callable(app.launcher.entry)


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_shell_scripts_are_executable_and_parse(script):
    assert os.access(script, os.X_OK), f"{script} is not executable"
    text = script.read_text(encoding="utf-8")
    assert "set -euo pipefail" in text
    subprocess.run(["bash", "-n", str(script)], check=True)


def _png_size(path: Path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def test_desktop_entry_and_icons():
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.optionxform = str
    cfg.read(ROOT / "packaging" / "furitsuke.desktop", encoding="utf-8")
    entry = cfg["Desktop Entry"]
    assert entry["Type"] == "Application"
    assert entry["Exec"].split()[0] == "furitsuke"
    assert entry["Icon"] == "furitsuke"
    ET.parse(ROOT / "app" / "resources" / "icons" / "furitsuke.svg")  # well-formed
    for size in (16, 32, 48, 64, 128, 256):
        assert _png_size(ROOT / "app" / "resources" / "icons" / f"{size}x{size}" / "furitsuke.png") == (size, size)
    assert _png_size(ROOT / "app" / "resources" / "icons" / "furitsuke.png") == (256, 256)


def _readme_test_command() -> str:
    # Exactly the extraction .ci/run performs.
    out = subprocess.run(
        ["bash", "-c", "sed -n '/<!-- ci:test-command -->/,/<!-- \\/ci:test-command -->/p' README.md"
                       " | grep -v -e '^<!--' -e '^```'"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    )
    return out.stdout.strip()


def test_ci_runs_the_readme_test_command():
    cmd = _readme_test_command()
    assert cmd.count("\n") == 0, "the README's test command must be one line"
    assert cmd == "./setup.sh test"
    # what that command does: the apt packages the tests need, the venv and package, the whole suite
    setup = (ROOT / "setup.sh").read_text(encoding="utf-8")
    assert 'pip install -e ".$extras"' in setup and "extras=\"$([ \"$what\" = test ] && echo '[test]'" in setup
    assert "python -m pytest" in setup and "xvfb-run" in setup
    for pkg in ("xvfb", "libxcb-cursor0", "libportaudio2", "pulseaudio"):
        assert pkg in setup
    assert "sudo" in setup and "apt-get install" in setup
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "ci:test-command" in ci and '"$TEST_CMD"' in ci
    assert '-eq 5' in ci  # "no tests ran" is a failure


def test_the_setup_script_installs_only_what_is_missing():
    """./setup.sh asks dpkg for each package and installs only the missing ones
    (run here with a dpkg that says "installed" to everything, and no pip or venv
    work: a stub python3 answers the venv probe and stops the script there)."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        bin_dir = Path(d)
        (bin_dir / "dpkg").write_text("#!/bin/sh\necho \"$@\" >> %s/asked\nexit 0\n" % d)
        (bin_dir / "apt-get").write_text("#!/bin/sh\necho apt-get \"$@\" >> %s/apt\nexit 0\n" % d)
        (bin_dir / "python3").write_text("#!/bin/sh\nexit 0\n")
        (bin_dir / "npm").write_text("#!/bin/sh\nexit 0\n")
        for f in ("dpkg", "apt-get", "python3", "npm"):
            os.chmod(bin_dir / f, 0o755)
        clone = bin_dir / "clone"
        clone.mkdir()
        (clone / "setup.sh").write_text((ROOT / "setup.sh").read_text(encoding="utf-8"))
        env = dict(os.environ, PATH=f"{bin_dir}:/usr/bin:/bin")
        r = subprocess.run(["bash", str(clone / "setup.sh"), "test"], cwd=clone, env=env,
                           capture_output=True, text=True, timeout=60)
        asked = (bin_dir / "asked").read_text()
        assert "-s pulseaudio" in asked and "-s libxcb-cursor0" in asked
        assert not (bin_dir / "apt").exists(), "installed packages that were there"
        assert r.returncode != 0  # no real venv here: it stops at the venv step, after the system check


def test_a_second_start_installs_nothing_and_a_changed_pyproject_installs_again():
    """./setup.sh start reinstalled on every start (about 10 s of black screen, issue 27 item 2); now a stamp
    of pyproject.toml in .venv skips pip when nothing changed. Run with stubs: dpkg says "installed", the
    venv's pip logs its calls, the venv's furitsuke prints its arguments."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        stubs = d / "bin"
        stubs.mkdir()
        (stubs / "dpkg").write_text("#!/bin/sh\nexit 0\n")
        (stubs / "python3").write_text("#!/bin/sh\nexit 0\n")
        clone = d / "clone"
        venv_bin = clone / ".venv" / "bin"
        venv_bin.mkdir(parents=True)
        (venv_bin / "activate").write_text(f'PATH="{venv_bin}:$PATH"\n')
        (venv_bin / "python").write_text("#!/bin/sh\ncase \"$*\" in *sys.version*) echo 3.11.2;; esac\nexit 0\n")
        (venv_bin / "pip").write_text(f"#!/bin/sh\necho \"$@\" >> {d}/pip\necho Collecting numpy\nexit 0\n")
        (venv_bin / "furitsuke").write_text("#!/bin/sh\necho started \"$@\"\n")
        for f in [*stubs.iterdir(), *venv_bin.iterdir()]:
            os.chmod(f, 0o755)
        (clone / "setup.sh").write_text((ROOT / "setup.sh").read_text(encoding="utf-8"))
        (clone / "pyproject.toml").write_text("[project]\nname = 'furitsuke'\n")
        env = dict(os.environ, PATH=f"{stubs}:/usr/bin:/bin")

        def start():
            r = subprocess.run(["bash", str(clone / "setup.sh"), "start", "--x"], cwd=clone, env=env,
                               capture_output=True, text=True, timeout=60)
            assert r.returncode == 0, r.stderr
            assert r.stdout.splitlines()[-1] == "started --demo --x", r.stdout
            pip = d / "pip"
            calls = pip.read_text().splitlines() if pip.exists() else []
            pip.unlink(missing_ok=True)
            return calls, r.stdout

        calls, out = start()
        assert calls == ["install -e ."] and "setup: installing Furitsuke" in out and "Collecting numpy" in out
        calls, out = start()
        assert calls == [] and out.strip() == "started --demo --x", out  # nothing changed: straight to the editor
        (clone / "pyproject.toml").write_text("[project]\nname = 'furitsuke'\nversion = '2'\n")
        calls, out = start()
        assert calls == ["install -e ."] and "pyproject.toml changed" in out


def test_readme_documents_every_sub_command():
    from engine.cli import build_parser

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    parser = build_parser()

    def subparsers(p):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                return action.choices
        return {}

    missing = []
    for name, sub in subparsers(parser).items():
        children = subparsers(sub)
        for full, p in ([(f"{name} {c}", cp) for c, cp in children.items()] if children else [(name, sub)]):
            if f"furitsuke {full}" not in readme:
                missing.append(full)
                continue
            for action in p._actions:
                for flag in action.option_strings:
                    if flag.startswith("--") and flag != "--help" and flag not in readme:
                        missing.append(f"{full} {flag}")
    assert not missing, f"README's command-line reference lacks: {missing}"
