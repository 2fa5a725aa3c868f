#!/usr/bin/env python3
"""Checks that every documentation page a source comment cites exists in the repository.

Rules, over the text files under services/ gateway/ hmi/ tests/ idl/ deploy/ cmake/ and the root
CMakeLists.txt:
  1. a design page (model, control, architecture, calibration, cells, reference-results) is cited
     with its path, docs/design/<page>.md; a bare "model.md" or any other prefix is an error;
  2. every cited docs/... page exists;
  3. a section named after a design page in quotes (docs/design/model.md "Elastic cables", also
     with a comma between) is a heading of that page.
Usage: check_citations.py [--root DIR] | --self-test.  Exit 0 when clean, 1 with one line per
problem ("FILE:LINE: message").
"""
import argparse
import os
import pathlib
import re
import sys
import tempfile

DESIGN_PAGES = ("model", "control", "architecture", "calibration", "cells", "reference-results")
SCANNED = ("services", "gateway", "hmi", "tests", "idl", "deploy", "cmake")
SKIPPED_DIRS = {"node_modules", "dist", ".git", "__pycache__"}
SELF = pathlib.Path(__file__).resolve()

MD_TOKEN = re.compile(r"[\w./-]*\.md\b")
SECTION_AFTER = re.compile(r'^\s*,?\s*"([^"]+)"')
COMMENT_LEADER = re.compile(r"^\s*(//+|#+|\*+|/\*+|<!--|--|;+)?\s*")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$")


def headings(page: pathlib.Path) -> set[str]:
    found, fenced = set(), False
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif not fenced:
            m = HEADING.match(line)
            if m:
                found.add(m.group(1))
    return found


def source_files(root: pathlib.Path):
    tops = [root / d for d in SCANNED if (root / d).is_dir()]
    if (root / "CMakeLists.txt").is_file():
        yield root / "CMakeLists.txt"
    for top in tops:
        for directory, subdirs, files in os.walk(top):
            subdirs[:] = sorted(d for d in subdirs if d not in SKIPPED_DIRS)
            for name in sorted(files):
                path = pathlib.Path(directory, name)
                if not path.is_file() or path.resolve() == SELF or path.stat().st_size > 2_000_000:
                    continue
                if b"\0" in path.read_bytes():
                    continue  # binary
                yield path


def check(root: pathlib.Path, counts: dict | None = None) -> list[str]:
    problems: list[str] = []
    heading_cache: dict[pathlib.Path, set[str]] = {}
    counts = counts if counts is not None else {}
    counts.update(files=0, citations=0)
    for path in source_files(root):
        counts["files"] += 1
        rel = path.relative_to(root)
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        for number, line in enumerate(lines, start=1):
            for m in MD_TOKEN.finditer(line):
                token = m.group(0).rstrip(".")
                if not token.endswith(".md"):
                    continue
                name = token.rsplit("/", 1)[-1][: -len(".md")]
                where = f"{rel}:{number}"
                counts["citations"] += 1
                if name in DESIGN_PAGES and token != f"docs/design/{name}.md":
                    problems.append(f"{where}: cites '{token}'; design pages are cited as "
                                    f"docs/design/{name}.md")
                    continue
                if not token.startswith("docs/"):
                    continue
                page = root / token
                if not page.is_file():
                    problems.append(f"{where}: cites '{token}', which is not in the repository")
                    continue
                if not token.startswith("docs/design/"):
                    continue
                rest = line[m.end():]
                if rest.count('"') % 2 == 1 and number < len(lines):  # section wraps to the next line
                    rest += " " + COMMENT_LEADER.sub("", lines[number], count=1)
                section = SECTION_AFTER.match(rest)
                if section:
                    title = " ".join(section.group(1).split())
                    if page not in heading_cache:
                        heading_cache[page] = headings(page)
                    if title not in heading_cache[page]:
                        problems.append(f"{where}: cites section \"{title}\" of {token}, which has "
                                        f"no such heading")
    return problems


def self_test() -> int:
    """The rules on a small tree with one violation of each kind, and a clean citation."""
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        (root / "docs/design").mkdir(parents=True)
        (root / "docs/design/model.md").write_text("# Model\n\n## Elastic cables\n\n```\n# not a heading\n```\n")
        (root / "services").mkdir()
        (root / "services/a.hpp").write_text(
            '// fine (docs/design/model.md "Elastic cables")\n'
            '// fine, wrapped (docs/design/model.md, "Elastic\n'
            '// cables")\n'
            "// bare (model.md)\n"
            "// other prefix (spec/cells.md)\n"
            "// missing page (docs/design/control.md)\n"
            "// missing docs page (docs/nowhere.md)\n"
            '// missing section (docs/design/model.md "Dynamics")\n'
            '// fenced is no heading (docs/design/model.md "not a heading")\n')
        got = check(root)
        expected = [
            "services/a.hpp:4: cites 'model.md'",
            "services/a.hpp:5: cites 'spec/cells.md'",
            "services/a.hpp:6: cites 'docs/design/control.md', which is not",
            "services/a.hpp:7: cites 'docs/nowhere.md', which is not",
            'services/a.hpp:8: cites section "Dynamics"',
            'services/a.hpp:9: cites section "not a heading"',
        ]
        missing = [e for e in expected if not any(g.startswith(e) for g in got)]
        if missing or len(got) != len(expected):
            print("self-test failed\n  expected:\n    " + "\n    ".join(expected) +
                  "\n  got:\n    " + "\n    ".join(got))
            return 1
    print(f"self-test passed: {len(expected)} violations found, the clean citations accepted")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=pathlib.Path, default=SELF.parents[2])
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    if args.self_test:
        return self_test()
    counts: dict = {}
    problems = check(args.root.resolve(), counts)
    if counts["files"] < 100 or counts["citations"] == 0:
        problems.append(f"{args.root}: {counts['files']} files, {counts['citations']} page citations "
                        "scanned: not the repository's sources")
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} citation problem(s)")
        return 1
    print(f"{counts['files']} files, {counts['citations']} page citations: every cited "
          "documentation page and section exists")
    return 0


if __name__ == "__main__":
    sys.exit(main())
