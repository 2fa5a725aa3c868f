#!/usr/bin/env python3
"""After ctest: no check may turn into a skip, and where the time went.

Reads the JUnit file of a ctest run (ctest --output-junit FILE) and
  - fails (exit 1) for every test that was skipped (ctest "notrun": SKIP_RETURN_CODE 77 or a
    SKIP_REGULAR_EXPRESSION) or that passed although Google Test reported a test "[  SKIPPED ]"
    inside it, unless the test's name matches a line of the allowed list;
  - prints the slowest N tests and the sum of test times.
The allowed list (tests/ci/allowed-skips.txt): one `REGEX  # why` per line; a skip is allowed only
where the machine lacks an optional tool, never for a check that did not hold.

Usage: ctest_summary.py JUNIT_XML ALLOWED_SKIPS [--slowest N] [--started EPOCH_SECONDS]
"""
import re
import sys
import time
import xml.etree.ElementTree as ET


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    junit, allowed_file = argv[1], argv[2]
    slowest = 15
    started = None
    if "--slowest" in argv:
        slowest = int(argv[argv.index("--slowest") + 1])
    if "--started" in argv:
        started = float(argv[argv.index("--started") + 1])
    allowed = []
    for line in open(allowed_file, encoding="utf-8"):
        pattern = line.split("#", 1)[0].strip()
        if pattern:
            allowed.append(re.compile(pattern))
    try:
        root = ET.parse(junit).getroot()
    except (OSError, ET.ParseError) as error:
        print(f"ctest summary: cannot read {junit}: {error}")
        return 1
    cases = list(root.iter("testcase"))
    times, skipped = [], []
    failed = sum(1 for c in cases if c.get("status") == "fail" or c.find("failure") is not None)
    for case in cases:
        name = case.get("name", "?")
        seconds = float(case.get("time", "0") or 0)
        times.append((seconds, name))
        status = case.get("status", "")
        output = "".join(e.text or "" for e in case.iter("system-out"))
        if status == "notrun" or case.find("skipped") is not None:
            reason = re.search(r"SKIP[^\n]*", output)
            skipped.append((name, reason.group(0) if reason else "skipped"))
        elif status == "run" and "[  SKIPPED ]" in output:
            reason = re.search(r"Skipped\n([^\n]*)", output)
            skipped.append((name, "Google Test skip: " + (reason.group(1) if reason else "[  SKIPPED ]")))
    times.sort(reverse=True)
    print(f"\nSlowest {min(slowest, len(times))} of {len(times)} tests (sum of test times {sum(t for t, _ in times) / 60:.1f} min):")
    for seconds, name in times[:slowest]:
        print(f"  {seconds:8.1f} s  {name}")
    bad = [(n, r) for n, r in skipped if not any(p.search(n) for p in allowed)]
    for name, reason in skipped:
        verdict = "allowed" if (name, reason) not in bad else "NOT ALLOWED"
        print(f"skipped ({verdict}): {name}: {reason}")
    if started is not None:
        elapsed = time.time() - started
        print(f"\nCI duration: {elapsed / 60:.1f} min ({elapsed:.0f} s)")
    if bad:
        print(f"ctest summary: {len(bad)} test(s) skipped that must run (tests/ci/allowed-skips.txt lists the allowed ones)")
    passed = len(cases) - failed - len(skipped)
    print(f"ctest: {passed} passed, {failed + len(bad)} failed, {len(skipped)} skipped")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
