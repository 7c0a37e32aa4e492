"""Entry script of the packaged program (PyInstaller freezes this file).

The same ``app.launcher:entry`` as the ``furitsuke`` console script:
sub-commands run the headless command line, anything else opens the editor.

Frozen, it also keeps numba's compiled code (librosa's beat tracker) from
being recompiled on every first run, which costs tens of seconds: numba's
user-wide cache keys a frozen program's functions by the *working directory*
(their file names are relative), so the cache missed whenever the program was
started from another folder, and nothing was shipped precompiled. Here the
cache is keyed by the module's folder inside the bundle, compiled for a
generic CPU (valid on any x86-64), and seeded from ``numba_cache/`` in the
bundle, which packaging/build.sh fills by running the built program once.
"""
import multiprocessing
import os
import sys


def _frozen_numba_cache() -> None:
    import importlib.abc
    import importlib.util
    import shutil

    bundle = getattr(sys, "_MEIPASS", os.path.dirname(sys.executable))
    os.environ.setdefault("NUMBA_CPU_NAME", "generic")
    target = os.environ.get("FURITSUKE_NUMBA_CACHE")
    if not target:
        from engine.paths import user_data_dir

        target = os.path.join(str(user_data_dir()), "cache", "numba")
        seed = os.path.join(bundle, "numba_cache")
        stamp = os.stat(sys.executable)
        marker = os.path.join(target, f".seeded-{int(stamp.st_mtime)}-{stamp.st_size}")
        if os.path.isdir(seed) and not os.path.exists(marker):
            try:
                shutil.copytree(seed, target, dirs_exist_ok=True)
                open(marker, "w").close()
            except OSError:
                pass  # an unwritable data folder only costs the compile time

    def patch(caching):
        cls = getattr(caching, "UserWideCacheLocator", None) or getattr(caching, "_UserWideCacheLocator", None)
        if cls is None:
            return

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            folder = os.path.dirname(py_file)
            if os.path.isabs(folder):
                folder = os.path.relpath(folder, bundle)
            self._cache_path = os.path.join(target, folder.replace("\\", "/").strip("./").replace("/", "_") or "_")

        cls.__init__ = __init__

    class _Loader(importlib.abc.Loader):
        def __init__(self, inner):
            self.inner = inner

        def create_module(self, spec):
            return self.inner.create_module(spec)

        def exec_module(self, module):
            self.inner.exec_module(module)
            patch(module)

    class _Finder(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target_=None):
            if name != "numba.core.caching":
                return None
            sys.meta_path.remove(self)
            spec = importlib.util.find_spec(name)
            if spec is not None and spec.loader is not None:
                spec.loader = _Loader(spec.loader)
            return spec

    sys.meta_path.insert(0, _Finder())


if __name__ == "__main__":
    multiprocessing.freeze_support()
    if getattr(sys, "frozen", False):
        _frozen_numba_cache()
    from app.launcher import entry

    sys.exit(entry())
