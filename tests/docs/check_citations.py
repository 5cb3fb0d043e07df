#!/usr/bin/env python3
"""Every citation of the repository's docs resolves inside the repository.

Scans the source tree (engine/, plugins/, sdk/, tests/, examples/, config/, README.md, docs/) line by line and
fails, naming file:line, when
  * a citation of the math reference names a section that docs/math.md has no heading for: the path form followed
    by section references, e.g. "docs/math.md §5.4 a)", "§5.1-5.3", "§3/§10.3", "§2.9 and §10.2" (every number
    must be a "## N." or "### N.M" heading of docs/math.md; a range checks both ends);
  * a citation of the architecture document with a quoted section name has no heading starting with that name;
  * a path under docs/ does not exist;
  * the math reference or the architecture document is cited by its bare file name outside docs/ (the path form
    is the one that resolves), or the team's working folder (shared/spec) is cited.
Standard library only; exit status 0 when everything resolves, 1 otherwise (each problem on its own line).

  check_citations.py [--root DIR]   check the tree at DIR (default: the repository holding this script)
  check_citations.py --self-test    check that a tree with bad citations fails, and with good ones passes
"""
import argparse
import os
import re
import sys
import tempfile

SCAN = ["engine", "plugins", "sdk", "tests", "examples", "config", "README.md", "docs"]
MAX_BYTES = 1 << 20  # data files (the EuRoC logs) are not read
SELF = os.path.abspath(__file__)

MATH_FILE = "math" + ".md"  # spelled apart so that this file does not cite itself
ARCH_FILE = "architecture" + ".md"
REF = r"§\d+(?:\.\d+)?(?:-\d+(?:\.\d+)?)?"
MATH_CITE = re.compile(r"docs/math\.md`?\s*(" + REF + r"(?:\s*(?:,|/|and|or)\s*" + REF + r")*)")
ARCH_CITE = re.compile(r"docs/architecture\.md`?\s*\"([^\"]+)\"")
DOCS_PATH = re.compile(r"(?<![\w/.-])docs/([\w./-]*)")
BARE = re.compile(r"(?<![\w/.-])(?:math|architecture)\.md")
SHARED_SPEC = re.compile(r"shared/spec")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*$")
SECTION = re.compile(r"^#{2,3}\s+(\d+(?:\.\d+)?)[.\s]")


def headings(path):
    with open(path, encoding="utf-8") as f:
        return [m.group(1) for m in map(HEADING.match, f) if m]


def math_sections(path):
    with open(path, encoding="utf-8") as f:
        return {m.group(1) for m in map(SECTION.match, f) if m}


def files_to_scan(root):
    for entry in SCAN:
        top = os.path.join(root, entry)
        if os.path.isfile(top):
            yield top
        for dirpath, dirnames, filenames in os.walk(top):
            dirnames[:] = sorted(d for d in dirnames if not d.startswith((".", "build")))
            for name in sorted(filenames):
                yield os.path.join(dirpath, name)


def read_lines(path):
    if os.path.abspath(path) == SELF or os.path.getsize(path) > MAX_BYTES:
        return None
    with open(path, "rb") as f:
        data = f.read()
    if b"\0" in data:
        return None
    return data.decode("utf-8", errors="replace").splitlines()


def check(root):
    docs = os.path.join(root, "docs")
    math_path = os.path.join(docs, MATH_FILE)
    arch_path = os.path.join(docs, ARCH_FILE)
    sections = math_sections(math_path) if os.path.isfile(math_path) else set()
    arch_headings = headings(arch_path) if os.path.isfile(arch_path) else []
    problems = []
    for path in files_to_scan(root):
        lines = read_lines(path)
        if lines is None:
            continue
        rel = os.path.relpath(path, root)
        in_docs = rel.split(os.sep)[0] == "docs"
        for number, line in enumerate(lines, 1):
            where = f"{rel}:{number}"
            for m in DOCS_PATH.finditer(line):
                target = m.group(1).rstrip(".,:;)`'\"")
                if not os.path.exists(os.path.join(docs, target)):
                    problems.append(f"{where}: docs/{target} does not exist")
            for m in MATH_CITE.finditer(line):
                for ref in re.findall(REF, m.group(1)):
                    for end in ref[1:].split("-"):
                        if end not in sections:
                            problems.append(f"{where}: docs/{MATH_FILE} has no section §{end} (cited as '{m.group(0)}')")
            for m in ARCH_CITE.finditer(line):
                name = m.group(1).lower()
                if not any(h.lower().startswith(name) for h in arch_headings):
                    problems.append(f"{where}: docs/{ARCH_FILE} has no section \"{m.group(1)}\"")
            if not in_docs:
                for m in BARE.finditer(line):
                    problems.append(f"{where}: '{m.group(0)}' cited without its path: write docs/{m.group(0)}")
            if SHARED_SPEC.search(line):
                problems.append(f"{where}: cites the working folder shared/spec; cite the copy in docs/ instead")
    return problems


def self_test():
    """A tree with one good and several bad citations: only the bad ones are reported, each with file:line."""
    with tempfile.TemporaryDirectory() as root:
        os.makedirs(os.path.join(root, "docs"))
        os.makedirs(os.path.join(root, "engine"))
        with open(os.path.join(root, "docs", MATH_FILE), "w", encoding="utf-8") as f:
            f.write("# m\n## 1. One\n### 1.2 Two\n## 10. Ten\n### 10.1 Item\n")
        with open(os.path.join(root, "docs", ARCH_FILE), "w", encoding="utf-8") as f:
            f.write("# a\n## Engine\n### Command line\n")
        good = ("// docs/math.md §1, §1.2 and §10.1; docs/math.md §1-10 a); docs/architecture.md \"Command line\"\n"
                "// see docs/ and docs/" + MATH_FILE + "'s test vectors\n")
        bad = ("// docs/math.md §1.3 here\n"            # 1: no such sub-section
               "// docs/math.md §1.2-2 range\n"         # 2: range end missing
               "// docs/architecture.md \"Scheduler\"\n"  # 3: no such heading
               "// see docs/missing.md\n"               # 4: no such file
               "// " + MATH_FILE + " §1\n"              # 5: bare name
               "// shared/" + "spec/x\n")               # 6: working folder
        with open(os.path.join(root, "engine", "good.cpp"), "w", encoding="utf-8") as f:
            f.write(good)
        with open(os.path.join(root, "README.md"), "w", encoding="utf-8") as f:
            f.write(bad)
        problems = check(root)
        expected = [f"README.md:{n}:" for n in range(1, 7)]
        missing = [e for e in expected if not any(p.startswith(e) for p in problems)]
        unexpected = [p for p in problems if not p.startswith("README.md:")]
        for p in problems:
            print("  (expected) " + p)
        if missing or unexpected or len(problems) != len(expected):
            print("self-test FAILED: missing " + str(missing) + ", unexpected " + str(unexpected))
            return 1
        print(f"self-test: the {len(problems)} bad citations were reported, the good ones were not")
        return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.dirname(SELF))))
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    if args.self_test:
        return self_test()
    problems = check(args.root)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} citation(s) do not resolve in {args.root}/docs")
        return 1
    print(f"every docs/ citation under {args.root} resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
