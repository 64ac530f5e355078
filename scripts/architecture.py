#!/usr/bin/env python3
"""The shape of `src/`, measured: files over the line limit, functions over
the length limit, `pub(super)` items, and import circles between files.

    scripts/architecture.py [--check] [--json]

An import is an edge from the file that writes a `use` (or a `crate::`
path) to the file that defines what it names, followed through `pub use`
re-exports; a circle is a strongly connected set of two or more files.
Test modules (`#[cfg(test)] mod tests`) are left out: they may reach
anywhere. With `--check` the limits of ARCHITECTURE.md are enforced (exit 1
naming each breach): no file over MAX_FILE_LINES lines, no function over
MAX_FN_LINES, no import circle.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
MAX_FILE_LINES = 500
MAX_FN_LINES = 80

FN = re.compile(r"^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?(extern\s+\"C\"\s+)?fn\s+(\w+)")
TESTS = re.compile(r"^\s*#\[cfg\(test\)\]\s*$")


def module_of(path: Path) -> tuple[str, ...]:
    rel = path.relative_to(SRC).with_suffix("")
    parts = rel.parts
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def without_comments(line: str) -> str:
    """A line without its string literals and `//` comment (roughly: enough
    for `use` declarations and paths)."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    return re.sub(r"//.*$", "", line)


def production_lines(text: str) -> list[str]:
    """The file's code lines up to its `#[cfg(test)] mod tests` (if any),
    without comments and strings."""
    lines = [without_comments(line) for line in text.splitlines()]
    for i, line in enumerate(lines):
        if TESTS.match(line) and i + 1 < len(lines) and re.match(r"^\s*mod\s+\w+\s*(\{|;)", lines[i + 1]):
            return lines[:i]
    return lines


def use_trees(code: str) -> list[str]:
    """Every path a `use` declaration names, braces expanded."""
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", code):
        paths += expand(re.sub(r"\s+", "", re.sub(r"\s+as\s+\w+", "", m[1])))
    return paths


def expand(tree: str) -> list[str]:
    if "{" not in tree:
        return [tree]
    head, rest = tree.split("{", 1)
    if "}" not in rest:
        return []
    inner = rest[: rest.rindex("}")]
    out, depth, start = [], 0, 0
    for i, c in enumerate(inner + ","):
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == "," and depth == 0:
            part = inner[start:i]
            start = i + 1
            if part:
                out += [head + p for p in expand(part)]
    return out


class Crate:
    def __init__(self) -> None:
        self.files = {module_of(p): p for p in sorted(SRC.rglob("*.rs")) if p.name != "main.rs"}
        self.code = {m: "\n".join(production_lines(p.read_text())) for m, p in self.files.items()}
        self.reexports = {m: self.reexports_of(m) for m in self.files}

    def reexports_of(self, module: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
        """Names this module re-exports (`pub use`), to the absolute path
        they come from."""
        out = {}
        for m in re.finditer(r"\bpub(\([^)]*\))?\s+use\s+([^;]+);", self.code[module]):
            for path in expand(re.sub(r"\s+", "", re.sub(r"\s+as\s+\w+", "", m[2]))):
                absolute = self.absolute(module, path.split("::"))
                if absolute:
                    out[absolute[-1]] = absolute
        return out

    def absolute(self, module: tuple[str, ...], segments: list[str]) -> tuple[str, ...] | None:
        segments = [s for s in segments if s]
        if not segments:
            return None
        if segments[0] == "crate":
            return tuple(segments[1:])
        if segments[0] in ("super", "self"):
            base = list(module)
            while segments and segments[0] in ("super", "self"):
                if segments.pop(0) == "super":
                    base = base[:-1]
            return tuple(base + segments)
        if (module + (segments[0],)) in self.files:
            return module + tuple(segments)
        return None

    def defining_file(self, path: tuple[str, ...], depth: int = 0) -> tuple[str, ...] | None:
        """The module file that defines what `path` names."""
        for n in range(len(path), -1, -1):
            module = path[:n]
            if module in self.files:
                rest = path[n:]
                if rest and rest[0] in self.reexports[module] and depth < 10:
                    target = self.reexports[module][rest[0]]
                    if target[: len(module)] != module or len(target) > len(module) + 1 or target != module + rest[:1]:
                        found = self.defining_file(target + rest[1:], depth + 1)
                        if found is not None:
                            return found
                return module
        return None

    def edges(self) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
        graph: dict[tuple[str, ...], set[tuple[str, ...]]] = {m: set() for m in self.files}
        self.why: dict[tuple, str] = {}
        for module, code in self.code.items():
            code_no_use = re.sub(r"\bpub(\([^)]*\))?\s+use\s+[^;]+;", "", code)
            paths = [p.split("::") for p in use_trees(code_no_use)]
            paths += [m[0].split("::") for m in re.finditer(r"\bcrate(::\w+)+", code_no_use)]
            paths += [m[0].split("::") for m in re.finditer(r"\bsuper(::\w+)+", code_no_use)]
            for segments in paths:
                absolute = self.absolute(module, [s for s in segments if s not in ("*",)])
                if absolute is None:
                    continue
                target = self.defining_file(absolute)
                if target is not None and target != module and target != ():
                    graph[module].add(target)
                    self.why.setdefault((module, target), "::".join(segments))
        return graph


def circles(graph: dict) -> list[list[tuple[str, ...]]]:
    """Strongly connected components of two or more files (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def long_functions(path: Path) -> list[tuple[str, int, int]]:
    lines = path.read_text().splitlines()
    out = []
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m or line.rstrip().endswith(";"):
            continue
        indent = m[1]
        for j in range(i, len(lines)):
            if lines[j].rstrip().endswith(";") and j == i:
                break
            if lines[j] == indent + "}" or (j == i and line.rstrip().endswith("}")):
                length = j - i + 1
                if length > MAX_FN_LINES:
                    out.append((m[8], i + 1, length))
                break
    return out


def name(module: tuple[str, ...]) -> str:
    return str(CRATE.files[module].relative_to(ROOT))


def measure() -> dict:
    global CRATE
    CRATE = Crate()
    files = sorted(SRC.rglob("*.rs"))
    long_files = [(str(p.relative_to(ROOT)), n) for p in files if (n := len(p.read_text().splitlines())) > MAX_FILE_LINES]
    functions = [(str(p.relative_to(ROOT)), f, line, n) for p in files for f, line, n in long_functions(p)]
    pub_super = sum(len(re.findall(r"\bpub\(super\)", p.read_text())) for p in files)
    found = [[name(m) for m in c] for c in circles(CRATE.edges())]
    return {
        "files": len(files),
        "lines": sum(len(p.read_text().splitlines()) for p in files),
        "files_over_limit": long_files,
        "functions_over_limit": functions,
        "pub_super_items": pub_super,
        "import_circles": found,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail on a breach of the limits")
    parser.add_argument("--json", action="store_true", help="print the measures as JSON")
    parser.add_argument("--explain", action="store_true", help="name the import behind each edge of a circle")
    parser.add_argument("--src", type=Path, help="the tree to measure (default: this repository's src/)")
    args = parser.parse_args()
    if args.src is not None:
        global SRC, ROOT
        SRC = args.src.resolve()
        ROOT = SRC.parent
    m = measure()
    if args.json:
        print(json.dumps(m, indent=1))
    else:
        print(f"src/: {m['files']} files, {m['lines']} lines, {m['pub_super_items']} pub(super) items")
        for f, n in m["files_over_limit"]:
            print(f"file over {MAX_FILE_LINES} lines: {f} ({n})")
        for f, fn, line, n in m["functions_over_limit"]:
            print(f"function over {MAX_FN_LINES} lines: {f}:{line} {fn} ({n})")
        for c in m["import_circles"]:
            print(f"import circle: {', '.join(c)}")
            if args.explain:
                files = {name(x): x for x in CRATE.files}
                for a in c:
                    for b in c:
                        if (files[a], files[b]) in CRATE.why:
                            print(f"    {a} -> {b}: {CRATE.why[(files[a], files[b])]}")
    breaches = len(m["files_over_limit"]) + len(m["functions_over_limit"]) + len(m["import_circles"])
    return 1 if args.check and breaches else 0


if __name__ == "__main__":
    sys.exit(main())
