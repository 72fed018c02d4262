"""What ruff does not check of the style guide: no function in deeprl/ is longer than 80 lines (an
algorithm reads top to bottom in short pieces; the loops and the bookkeeping hold the rest)."""

import ast
from pathlib import Path

from conftest import REPO


def test_no_function_in_deeprl_is_longer_than_80_lines():
    long = []
    for path in sorted((REPO / "deeprl").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 80:
                long.append(f"{Path(path).relative_to(REPO)}:{node.lineno} {node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert long == []
