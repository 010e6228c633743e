#!/usr/bin/env python3
"""Mutation sampling for biped (written by helper "mut", session s11). A development tool, not product code.

Usage:
  mutate.py list MODULE                      # every mutant of MODULE, one line each
  mutate.py run MODULE --tests T1 [T2 ...] [--sample N] [--seed S] [--out FILE.jsonl] [--ops a,b]
  ONLY=3,17,42 mutate.py run MODULE --tests ...    # replay those mutant ids only
  SURVIVORS=FILE.jsonl mutate.py run MODULE --tests ...  # replay FILE's survivors, found by their text

MODULE is a path relative to the repository root (biped/sim/contacts.py).  Mutants are
made from the module as the repository's HEAD has it (ids are stable while it does not change),
written one at a time into the clone $BIPED_MUTATION_DIR/clone (default /tmp/biped_mutation), checked out at that HEAD (the
file is restored after each; --wt FILES copies those from the repository's working tree, for
tests not yet committed), and the tests (paths relative to the repository) run there with PYTHONPATH=clone, `-x -q -p no:randomly -n 0`, and a
timeout of 3x the clean run (at least 60 s).  Operators: cmp (< <= > >= == != is/is not
and in/not in flips), arith (+ -, * /), bool (and/or), not (drop a not), const (int c -> c+1, float
c -> 2c, 0 -> 1), minmax, truefalse, return (return X -> return None).
Text inside f-strings and docstrings is never touched.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

MAIN = Path(__file__).resolve().parents[2]  # the repository this script lies in
HERE = Path(os.environ.get("BIPED_MUTATION_DIR", "/tmp/biped_mutation"))  # the clone, logs and results
CLONE = HERE / "clone"
PY = str(MAIN / ".venv/bin/python")
CACHE = HERE / "numba_cache"

CMP_FLIP = {ast.Lt: "<=", ast.LtE: "<", ast.Gt: ">=", ast.GtE: ">", ast.Eq: "!=", ast.NotEq: "==",
            ast.Is: "is not", ast.IsNot: "is", ast.In: "not in", ast.NotIn: "in"}
CMP_TEXT = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=",
            ast.Is: "is", ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in"}
ARITH = {ast.Add: ("+", "-"), ast.Sub: ("-", "+"), ast.Mult: ("*", "/"), ast.Div: ("/", "*")}


class Sites(ast.NodeVisitor):
    def __init__(self, src: bytes):
        self.src = src
        self.starts = [0]
        for line in src.split(b"\n"):
            self.starts.append(self.starts[-1] + len(line) + 1)
        self.out: list[dict] = []
        self.skip_depth = 0

    def off(self, line: int, col: int) -> int:
        return self.starts[line - 1] + col

    def span(self, node) -> tuple[int, int]:
        return self.off(node.lineno, node.col_offset), self.off(node.end_lineno, node.end_col_offset)

    def add(self, node, op: str, edits: list[tuple[int, int, bytes]]):
        a = min(e[0] for e in edits)
        b = max(e[1] for e in edits)
        line_a = self.src.rfind(b"\n", 0, a) + 1
        line_b = self.src.find(b"\n", b)
        before = self.src[line_a:line_b].decode()
        mutated = bytearray(self.src)
        for s, e, r in sorted(edits, reverse=True):
            mutated[s:e] = r
        after = bytes(mutated[line_a:line_b + (len(mutated) - len(self.src))]).decode()
        self.out.append({"line": node.lineno, "op": op, "before": before.strip(), "after": after.strip(),
                         "edits": [(s, e, r.decode()) for s, e, r in edits]})

    def gap_replace(self, left_end: int, right_start: int, old: str, new: str):
        gap = self.src[left_end:right_start].decode()
        pat = re.escape(old).replace(r"\ ", r"\s+")
        if old.isalpha() or " " in old:
            pat = r"(?<![A-Za-z_])" + pat + r"(?![A-Za-z_])"
        elif old in ("<", ">"):
            pat = re.escape(old) + r"(?!=)"
        m = list(re.finditer(pat, gap))
        if len(m) != 1:
            return None
        s = left_end + len(gap[:m[0].start()].encode())
        e = left_end + len(gap[:m[0].end()].encode())
        return (s, e, new.encode())

    # nodes never entered
    def visit_JoinedStr(self, node):
        return

    def visit_AnnAssign(self, node):
        if node.value is not None:
            self.visit(node.value)

    def visit_FunctionDef(self, node):
        for d in node.decorator_list:
            self.visit(d)
        self.visit(node.args)
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            body = body[1:]
        for st in body:
            self.visit(st)

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_arguments(self, node):
        for d in node.defaults + [d for d in node.kw_defaults if d is not None]:
            self.visit(d)

    def visit_arg(self, node):
        return

    def visit_If(self, node):
        t = node.test
        if isinstance(t, ast.Name) and t.id == "TYPE_CHECKING":
            return
        self.generic_visit(node)

    def visit_Compare(self, node):
        left = node.left
        for op, right in zip(node.ops, node.comparators):
            if type(op) in CMP_FLIP:
                e = self.gap_replace(self.span(left)[1], self.span(right)[0], CMP_TEXT[type(op)], CMP_FLIP[type(op)])
                if e:
                    self.add(node, "cmp", [e])
            left = right
        self.generic_visit(node)

    def visit_BinOp(self, node):
        if type(node.op) in ARITH and not (isinstance(node.op, ast.Add) and _stringy(node)):
            old, new = ARITH[type(node.op)]
            e = self.gap_replace(self.span(node.left)[1], self.span(node.right)[0], old, new)
            if e:
                self.add(node, "arith", [e])
        self.generic_visit(node)

    def visit_AugAssign(self, node):
        if type(node.op) in ARITH:
            old, new = ARITH[type(node.op)]
            e = self.gap_replace(self.span(node.target)[1], self.span(node.value)[0], old + "=", new + "=")
            if e:
                self.add(node, "arith", [e])
        self.generic_visit(node)

    def visit_BoolOp(self, node):
        old, new = ("and", "or") if isinstance(node.op, ast.And) else ("or", "and")
        edits = []
        for l, r in zip(node.values, node.values[1:]):
            e = self.gap_replace(self.span(l)[1], self.span(r)[0], old, new)
            if not e:
                edits = []
                break
            edits.append(e)
        if edits:
            self.add(node, "bool", edits)
        self.generic_visit(node)

    def visit_UnaryOp(self, node):
        if isinstance(node.op, ast.Not):
            s = self.span(node)[0]
            gap = self.src[s:self.span(node.operand)[0]]  # "not ", or "not (" where the operand is parenthesised
            dropped = len(gap) - len(gap[3:].lstrip()) if gap.startswith(b"not") else len(gap)
            self.add(node, "not", [(s, s + dropped, b"")])  # the keyword and its spaces only: a "(" stays
        self.generic_visit(node)

    def visit_Constant(self, node):
        v = node.value
        s, e = self.span(node)
        if isinstance(v, bool):
            self.add(node, "truefalse", [(s, e, repr(not v).encode())])
        elif isinstance(v, int):
            self.add(node, "const", [(s, e, repr(v + 1).encode())])
        elif isinstance(v, float):
            self.add(node, "const", [(s, e, repr(v * 2 if v != 0 else 1.0).encode())])

    def visit_Name(self, node):
        if node.id in ("min", "max") and isinstance(node.ctx, ast.Load):
            s, e = self.span(node)
            self.add(node, "minmax", [(s, e, ("max" if node.id == "min" else "min").encode())])

    def visit_Attribute(self, node):
        # np.minimum / np.maximum, np.min / np.max
        swap = {"minimum": "maximum", "maximum": "minimum", "min": "max", "max": "min"}
        if node.attr in swap and isinstance(node.value, ast.Name) and node.value.id in ("np", "numpy"):
            e = self.span(node)[1]
            self.add(node, "minmax", [(e - len(node.attr), e, swap[node.attr].encode())])
        self.generic_visit(node)

    def visit_Return(self, node):
        v = node.value
        if v is not None and not (isinstance(v, ast.Constant) and v.value is None):
            s, e = self.span(v)
            self.add(node, "return", [(s, e, b"None")])
        self.generic_visit(node)

    def visit_Expr(self, node):  # bare strings (docstring-like) are skipped
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return
        self.generic_visit(node)


def _stringy(node) -> bool:
    for side in (node.left, node.right):
        if isinstance(side, (ast.JoinedStr,)) or (isinstance(side, ast.Constant) and isinstance(side.value, str)):
            return True
    return False


def mutants(module: str) -> tuple[bytes, list[dict]]:
    src = subprocess.run(["git", "-C", str(MAIN), "show", f"HEAD:{module}"], check=True, capture_output=True).stdout
    tree = ast.parse(src)
    body = tree.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    v = Sites(src)
    for st in body:
        # `from __future__`, __all__ lists, imports: nothing to flip there anyway
        v.visit(st)
    out = []
    for i, m in enumerate(sorted(v.out, key=lambda m: (m["edits"][0][0], m["op"]))):
        m["id"] = i
        out.append(m)
    return src, out


def apply(src: bytes, m: dict) -> bytes:
    b = bytearray(src)
    for s, e, r in sorted(m["edits"], reverse=True):
        b[s:e] = r.encode()
    return bytes(b)


def sync_clone(wt: list[str]):
    """The clone at the repository's last commit (others' uncommitted edits stay out), then the files in ``wt``
    (this helper's own uncommitted tests) copied from the repository's working tree."""
    if not CLONE.exists():
        subprocess.run(["git", "clone", "-q", str(MAIN), str(CLONE)], check=True)
    subprocess.run(["git", "-C", str(CLONE), "fetch", "-q", "origin"], check=True)
    subprocess.run(["git", "-C", str(CLONE), "checkout", "-q", "-f", "--detach", "origin/HEAD"], check=True)
    subprocess.run(["git", "-C", str(CLONE), "clean", "-q", "-f", "-d", "tests", "biped"], check=True)
    for path in wt:
        shutil.copy2(MAIN / path, CLONE / path)


def run_tests(tests: list[str], timeout: float) -> tuple[str, float, str]:
    env = dict(os.environ, PYTHONPATH=str(CLONE), BIPED_CACHE_DIR=str(CACHE), PYTHONDONTWRITEBYTECODE="1")
    cmd = ["nice", "-n", "10", PY, "-m", "pytest", *tests, "-x", "-q", "-p", "no:randomly", "-n", "0",
           "-p", "no:cacheprovider", "--durations=0", "-o", "addopts="]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=CLONE, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.time() - t0, ""
    tail = (p.stdout + p.stderr)[-1500:]
    return ("survived" if p.returncode == 0 else "killed"), time.time() - t0, tail


def _why(tail: str) -> str:
    """The failing test's name and its error line, from pytest's short summary."""
    lines = [l for l in tail.splitlines() if l.startswith(("FAILED", "ERROR"))]
    return (lines[0] if lines else tail.strip().splitlines()[-1] if tail.strip() else "")[:300]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["list", "run", "check"])
    ap.add_argument("module")
    ap.add_argument("--tests", nargs="*", default=[])
    ap.add_argument("--sample", type=int, default=0)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--ops", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--timeout", type=float, default=0)
    ap.add_argument("--skip-done", action="store_true", help="sample only mutants the --out file has not tried")
    ap.add_argument("--wt", nargs="*", default=[], help="files to take from the repository's working tree")
    ap.add_argument("--done", nargs="*", default=[],
                    help="with --skip-done: .jsonl files (earlier sessions') whose mutants are skipped too")
    a = ap.parse_args()
    src, ms = mutants(a.module)
    if a.ops:
        ms = [m for m in ms if m["op"] in a.ops.split(",")]
    if a.what == "list":
        for m in ms:
            print(f"{m['id']:4d} L{m['line']:<4d} {m['op']:9s} {m['before']!r} -> {m['after']!r}")
        print(len(ms), "mutants", file=sys.stderr)
        return
    only = os.environ.get("ONLY")
    survivors = os.environ.get("SURVIVORS")  # FILE.jsonl: replay its first pass's survivors, found by their text
    chosen = ms
    if survivors:
        recs = [r for r in map(json.loads, filter(str.strip, open(survivors))) if r["module"] == a.module]
        keep = [r for r in recs if not r.get("replay") and r["status"] != "killed"]
        by_text = {}
        for m in ms:
            by_text.setdefault((m["before"], m["after"]), []).append(m)
        chosen = []
        for r in keep:  # an edit above moves lines and, if it adds sites, ids; the text stays
            same = by_text.get((r["before"], r["after"]), [])
            pick = [m for m in same if m["id"] == r["id"]] or [m for m in same if m["line"] == r["line"]] or same[:1]
            if len(same) > 1 and not ([m for m in same if m["id"] == r["id"]] or [m for m in same if m["line"] == r["line"]]):
                pick = []  # the same text at several lines, neither its id nor its line left: not guessed
            if not pick:
                print(f"  not found at HEAD: L{r['line']} {r['after'][:80]}", file=sys.stderr)
            chosen += pick[:1]
        only = "survivors"
    elif only:
        ids = {int(x) for x in only.replace(" ", ",").split(",") if x}
        chosen = [m for m in ms if m["id"] in ids]
    elif a.skip_done:
        done = set()
        for f in [a.out, *a.done]:
            if f and Path(f).exists():
                done |= {(r["line"], r["before"], r["after"]) for r in map(json.loads, filter(str.strip, open(f)))}
        rest = [m for m in ms if (m["line"], m["before"], m["after"]) not in done]  # by text: ids move with operators
        chosen = sorted(random.Random(a.seed).sample(rest, min(a.sample, len(rest))), key=lambda m: m["id"])
    elif a.sample and a.sample < len(ms):
        chosen = sorted(random.Random(a.seed).sample(ms, a.sample), key=lambda m: m["id"])
    for m in chosen:  # every chosen mutant must compile
        compile(apply(src, m), a.module, "exec")
    sync_clone(a.wt)
    target = CLONE / a.module
    clean = src
    assert target.read_bytes() == clean, "the clone's module differs from the repository's HEAD"
    out = open(a.out or HERE / f"{Path(a.module).stem}.jsonl", "a")
    if a.what == "check":  # a crash mutant must be killed: the clone's module is the one imported
        target.write_bytes(clean + b"\nraise RuntimeError('mutant check: clone module imported')\n")
        try:
            status, dt, tail = run_tests(a.tests, 600)
        finally:
            target.write_bytes(clean)
        print("crash mutant:", status, f"{dt:.1f}s", "mutant check" in tail)
        return
    status, dt, tail = run_tests(a.tests, 1800)
    print(f"clean run: {status} {dt:.1f}s", flush=True)
    if status != "survived":
        print(tail)
        sys.exit(1)
    timeout = a.timeout or max(60.0, 3 * dt)
    keep = {d.name for d in CACHE.glob("numba-*")}
    stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
    counts = {}
    try:
        for m in chosen:
            target.write_bytes(apply(src, m))
            try:
                status, t, tail = run_tests(a.tests, timeout)
            finally:
                target.write_bytes(clean)
            for d in CACHE.glob("numba-*"):  # keep the clean code's compiled cache only
                if d.name not in keep:
                    shutil.rmtree(d, ignore_errors=True)
            counts[status] = counts.get(status, 0) + 1
            rec = {"stamp": stamp, "module": a.module, "tests": a.tests, "id": m["id"], "line": m["line"],
                   "op": m["op"], "before": m["before"], "after": m["after"], "status": status,
                   "seconds": round(t, 1), "replay": bool(only), "of": len(ms),
                   "why": _why(tail) if status == "killed" else ""}
            out.write(json.dumps(rec) + "\n")
            out.flush()
            print(f"{m['id']:4d} L{m['line']:<4d} {m['op']:9s} {status:8s} {t:6.1f}s  {m['after']}", flush=True)
    finally:
        target.write_bytes(clean)
    print("totals:", counts, "of", len(chosen), "chosen of", len(ms))


if __name__ == "__main__":
    main()
