#!/usr/bin/env python3
"""Counts JUnit results under a folder and prints "N passed, N failed".

Exits 1 if any test failed or errored, or if an expected result file is missing (a test
binary that crashed or never ran counts as a failure, not as silence)."""
import argparse
import fnmatch
import os
import sys
import xml.etree.ElementTree as ET


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("results")
    ap.add_argument("--expect", action="append", default=[], help="substring of a result file that must exist")
    ap.add_argument("--expect-glob", action="append", default=[], help="glob of result files, at least one")
    ap.add_argument("--logs", nargs="*", default=[], help="logs to point at on failure")
    a = ap.parse_args()
    passed = failed = skipped = 0
    files = []
    failures = []
    for root, _, names in os.walk(a.results):
        for n in names:
            if not n.endswith(".xml"):
                continue
            path = os.path.join(root, n)
            files.append(n)
            try:
                tree = ET.parse(path)
            except ET.ParseError as e:
                failed += 1
                failures.append(f"{n}: unreadable result ({e})")
                continue
            for case in tree.iter("testcase"):
                name = f"{n}: {case.get('classname', '')}.{case.get('name', '')}"
                if case.find("failure") is not None or case.find("error") is not None:
                    failed += 1
                    failures.append(name)
                elif case.find("skipped") is not None:
                    skipped += 1
                else:
                    passed += 1
    for e in a.expect:
        if not any(e in f for f in files):
            failed += 1
            failures.append(f"missing result: {e} (crashed or not run)")
    for g in a.expect_glob:
        if not any(fnmatch.fnmatch(f, g + "*") for f in files):
            failed += 1
            failures.append(f"missing result: {g} (crashed or not run)")
    for f in failures:
        print(f"FAILED {f}")
    if failures and a.logs:
        print("logs: " + " ".join(a.logs))
    print(f"{passed} passed, {failed} failed" + (f" ({skipped} skipped)" if skipped else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
