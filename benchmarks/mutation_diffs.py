"""The one-line change of each named mutant, from mutmut's mutated sources (for MUTATION.md).

    python benchmarks/mutation_diffs.py out/mutation/<group> NAMES_FILE

Prints ``name: -old  +new`` (the lines that differ between the mutant and the original
function, stripped)."""

import ast
import difflib
import sys
from pathlib import Path


def functions(path: Path) -> dict:
    tree = ast.parse(path.read_text())
    lines = path.read_text().splitlines()
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and "__mutmut_" in node.name:
            out[node.name] = lines[node.lineno - 1:node.end_lineno]
    return out


def main(work, names_file):
    names = Path(names_file).read_text().split()
    sources = {}
    for name in names:
        module, _, func = name.rpartition(".")
        if "xǁ" in name:  # a method: module.xǁClassǁmethod__mutmut_N
            module = name.split(".xǁ")[0]
            func = "xǁ" + name.split(".xǁ")[1]
        path = Path(work) / "mutants" / (module.replace(".", "/") + ".py")
        if path not in sources:
            sources[path] = functions(path)
        fns = sources[path]
        orig = fns.get(func.rsplit("__mutmut_", 1)[0] + "__mutmut_orig")
        mut = fns.get(func)
        if orig is None or mut is None:
            print(f"{name}: (source not found)")
            continue
        diff = [d for d in difflib.ndiff(orig[1:], mut[1:]) if d[:1] in "-+"]
        print(f"{name}: " + "  ".join(d[0] + d[1:].strip() for d in diff))


if __name__ == "__main__":
    main(*sys.argv[1:])
