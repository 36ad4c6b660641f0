"""Make every test tolerance explicit: add ``abs=0`` / ``atol=0`` where a default is implied.

Usage (from the repository root)::

    python tools/explicit_tolerances.py tests/test_x.py [...]   # default: tests/*.py

For each call that ``tests/test_tolerances.py`` would flag it appends, before the
closing parenthesis, ``abs=0`` to an ``approx`` with ``rel=``, ``rel=1e-6, abs=0``
(pytest's default relative tolerance) to a bare ``approx``, and ``atol=0`` or
``rtol=1e-5, atol=0`` to ``np.allclose`` / ``np.isclose``.  It prints each edit.
Then run the edited tests: a comparison with an exact zero, or of a quantity that
carries rounding noise of its own scale, needs a hand-chosen absolute tolerance in
its unit instead; and re-wrap lines that ``ruff`` reports as too long.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers import EXEMPT, REQUIRED_KEYWORD


def _edits(text: str) -> list[tuple[int, int, str]]:
    out = []
    lines = text.splitlines()
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
        owner = f.value.id if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) \
            else None
        need = REQUIRED_KEYWORD.get(name)
        if need is None or (name != "approx" and owner not in ("np", "numpy")):
            continue
        kws = {k.arg for k in node.keywords}
        if need in kws or None in kws or EXEMPT in lines[node.lineno - 1]:
            continue
        if name == "approx":
            add = "abs=0" if "rel" in kws else "rel=1e-6, abs=0"
        else:
            add = "atol=0" if "rtol" in kws else "rtol=1e-5, atol=0"
        out.append((node.end_lineno, node.end_col_offset, add))
    return out


def fix(path: Path) -> int:
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    edits = _edits(text)
    for ln, col, add in sorted(edits, reverse=True):
        line = lines[ln - 1]
        if line[col - 1] != ")":
            print(f"{path}:{ln}: cannot edit this call automatically; state {add} by hand")
            continue
        lines[ln - 1] = line[:col - 1] + ", " + add + line[col - 1:]
        print(f"{path}:{ln}: + {add}")
    if edits:
        path.write_text("".join(lines), encoding="utf-8")
    return len(edits)


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or sorted(Path("tests").glob("*.py"))
    total = sum(fix(p) for p in paths)
    print(f"{total} call(s) made explicit")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
