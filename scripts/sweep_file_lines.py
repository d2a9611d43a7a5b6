"""Source lines of the code that parses, validates and expands a sweep file, then and now.

Usage: python scripts/sweep_file_lines.py [--list]

The measure: the lines of the top-level definitions below (constants, models, validators,
``load_sweep``, the range expansion and their helpers, the command-options check included
wherever it lives), blank lines, comment lines and docstrings (module, class, function and
attribute docstrings) left out. Left out of every count: the machinery the sweep file shares
with case files (the YAML reader, ``validation_problems``, the unit parser, the dump of a
checked case that the digests take, ``io.digest.canonical_case``), the dataclasses
the expansion returns (``Sweep``, ``SweepCase``, the same fields then and now) and the case
naming by swept values (``swept_title``, ``_file_name``, issue 14 item 10, added after the
hand-written version; the lines of the expansion that call them are counted).

"hand-written" is ``ssto_cli/batch/sweep.py`` at fe5d8c7^ (the last commit before the one that
first checked sweep files with a pydantic model); "ad3ab45" the pydantic version this count
started from; "now" the working tree. ``--list`` prints each definition's count.
"""

import argparse
import ast
import io
import subprocess
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HAND_WRITTEN = "fe5d8c7^"

VERSIONS: dict[str, tuple[str | None, dict[str, tuple[str, ...]]]] = {
    "hand-written": (HAND_WRITTEN, {"ssto_cli/batch/sweep.py": (
        "_RESERVED_OPTIONS", "_SWEEP_KEYS", "_RANGE_KEYS", "_MAX_CASES", "_NUMBER", "_problem",
        "_schema_problem", "_split_number", "expand_range", "_get", "_set", "_snake",
        "_command_options", "load_sweep")}),
    "ad3ab45": ("ad3ab45", {
        "ssto_cli/batch/sweep.py": (
            "_RESERVED_OPTIONS", "_MAX_CASES", "_NUMBER", "_problem", "_get", "_set", "_snake",
            "CommandOptionsError", "OptionsChecker", "_number", "_End", "SweepRange",
            "_not_empty", "_case_field", "_Field", "_Parameter", "SweepFile", "load_sweep"),
        "ssto_cli/cli.py": ("_check_command_options",)}),
    "now": (None, {
        "ssto_cli/batch/sweep.py": (
            "_RESERVED_OPTIONS", "_MAX_CASES", "_NUMBER", "_get", "_set", "_snake",
            "OptionsChecker", "_in_unit_of", "_end", "_End", "SweepRange", "_case_field",
            "_CaseField", "_Values", "SweepFile", "load_sweep"),
        "ssto_cli/cli.py": ("_check_command_options",)}),
}
"""Each version: its git revision (None: the working tree) and the definitions counted."""


def code_lines(source: str, names: tuple[str, ...]) -> dict[str, int]:
    """Lines of code of each top-level definition named (0 for a name not defined)."""
    tree = ast.parse(source)
    docstrings: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(
                node.value.value, str):
            docstrings.update(range(node.lineno, node.end_lineno + 1))  # type: ignore[operator]
    code: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                            tokenize.DEDENT, tokenize.ENDMARKER):
            code.update(range(tok.start[0], tok.end[0] + 1))
    code -= docstrings
    counts = dict.fromkeys(names, 0)
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            name = node.name
        elif isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            name = node.target.id
        else:
            continue
        if name in counts:
            first = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])])
            counts[name] = len(code & set(range(first, node.end_lineno + 1)))  # type: ignore[operator]
    return counts


def measure(files: dict[str, tuple[str, ...]], rev: str | None) -> dict[str, int]:
    """``path:name`` -> lines, of the files at ``rev`` (None: the working tree)."""
    out: dict[str, int] = {}
    for path, names in files.items():
        source = (ROOT / path).read_text(encoding="utf-8") if rev is None else subprocess.run(
            ["git", "show", f"{rev}:{path}"], cwd=ROOT, check=True, capture_output=True,
            text=True).stdout
        out.update({f"{path}:{k}": v for k, v in code_lines(source, names).items()})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="each definition's count")
    args = parser.parse_args()
    totals = {}
    for label, (rev, files) in VERSIONS.items():
        counts = measure(files, rev)
        missing = [k for k, v in counts.items() if v == 0]
        if missing:
            raise SystemExit(f"{label}: not defined: {', '.join(missing)}")
        for key, n in counts.items() if args.list else ():
            print(f"  {label:12} {n:4}  {key}")
        totals[label] = sum(counts.values())
    first = totals["hand-written"]
    for label, n in totals.items():
        print(f"{label:12} {n:4} lines  {n / first:4.0%} of the hand-written")
    print("at most half: " + ("met" if 2 * totals["now"] <= first else "not met"))


if __name__ == "__main__":
    main()
