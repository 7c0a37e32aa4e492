"""Entry script of the packaged program (PyInstaller freezes this file).

The same ``app.launcher:entry`` as the ``furitsuke`` console script:
sub-commands run the headless command line, anything else opens the editor.
"""
import multiprocessing
import sys

if __name__ == "__main__":
    multiprocessing.freeze_support()
    from app.launcher import entry

    sys.exit(entry())
