"""Files people will open stay readable: no product module over 800 lines, no function over 120 (issue 22).

The product code is ``engine/`` and ``app/``. A function's size is from its ``def`` line to its
last line (docstring and comments included, decorators not); a method or nested function
counts on its own and inside the function that holds it.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PRODUCT = ("engine", "app")
MAX_FILE_LINES = 800
MAX_FUNCTION_LINES = 120


def _sources():
    for top in PRODUCT:
        for path in sorted((ROOT / top).rglob("*.py")):
            yield path.relative_to(ROOT).as_posix(), path.read_text(encoding="utf-8")


def _long_functions(source: str):
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines = node.end_lineno - node.lineno + 1
            if lines > MAX_FUNCTION_LINES:
                yield node.lineno, node.name, lines


def test_no_product_file_is_over_800_lines():
    over = [f"{rel}: {n} lines" for rel, src in _sources()
            if (n := len(src.splitlines())) > MAX_FILE_LINES]
    assert not over, f"files over {MAX_FILE_LINES} lines (split them by concept):\n" + "\n".join(over)


def test_no_product_function_is_over_120_lines():
    over = [f"{rel}:{line} {name}: {n} lines" for rel, src in _sources()
            for line, name, n in _long_functions(src)]
    assert not over, f"functions over {MAX_FUNCTION_LINES} lines (give their steps names):\n" + "\n".join(over)


def test_the_measures_count_what_they_say():
    src = "def f():\n" + "    x = 1\n" * 120 + "\n\nclass C:\n    def g(self):\n        pass\n"
    assert list(_long_functions(src)) == [(1, "f", 121)]
    assert not list(_long_functions("def f():\n" + "    x = 1\n" * 119))
