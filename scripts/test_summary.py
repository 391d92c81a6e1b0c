#!/usr/bin/python3
"""Summarises the JUnit XML results of every test suite and sets the exit code.

Usage: test_summary.py RESULTS_DIR --expect SUITE=N ...

Suites are told apart by file name, as catkin and scripts/test.sh write them: gtest-*.xml,
rostest-*.xml, pytest-*.xml. --expect SUITE=N requires at least N result files for SUITE (a suite
that should have run but wrote nothing is a failure, not a pass). Prints one line per suite and a
final "total: N passed, N failed" line; exits 1 on any failure, error or missing suite.
"""
import argparse
import collections
import glob
import os
import sys
import xml.etree.ElementTree as ET


def count(path):
    """(tests, failures, errors, skipped) of one JUnit file; an unreadable file is one error."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        print(f"  {path}: unreadable result file ({exc})")
        return 0, 0, 1, 0
    suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
    if root.tag == "testsuites" and not suites:
        suites = [root]
    t = f = e = s = 0
    for suite in suites:
        cases = suite.findall(".//testcase")
        if cases:
            t += len(cases)
            for c in cases:
                f += len(c.findall("failure"))
                e += len(c.findall("error"))
                s += len(c.findall("skipped"))
        else:
            t += int(suite.get("tests", 0))
            f += int(suite.get("failures", 0))
            e += int(suite.get("errors", 0))
            s += int(suite.get("skipped", 0))
    return t, f, e, s


def failed_cases(path, lines=12):
    """'name: last lines of the message' for each failed or errored case of one JUnit file, so that a
    CI log (which keeps only the console) says which assertion failed, not only which file."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return []
    out = []
    for c in root.iter("testcase"):
        for bad in c.findall("failure") + c.findall("error"):
            text = ((bad.get("message") or "") + "\n" + (bad.text or "")).strip().splitlines()
            name = f"{c.get('classname', '')}.{c.get('name', '')}".strip(".")
            out.append(f"{name}:\n" + "\n".join("        " + ln for ln in text[-lines:]))
    return out


def report_failed(path, results):
    print(f"  FAILED: {os.path.relpath(path, results)}")
    for case in failed_cases(path):
        print(f"    {case}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--expect", action="append", default=[], help="SUITE=N: at least N result files")
    args = ap.parse_args()
    expected = {}
    for item in args.expect:
        name, _, n = item.partition("=")
        expected[name] = int(n or 1)

    # rostest writes two files per .test: rostest-*.xml (the launch as one case, which fails when a
    # test node crashed or timed out) and rosunit-*.xml (the test node's own cases). Both belong to
    # the rostest suite; the launch case is counted only when it failed.
    files = collections.defaultdict(list)
    launches = collections.defaultdict(list)
    for path in sorted(glob.glob(os.path.join(args.results, "**", "*.xml"), recursive=True)):
        prefix = os.path.basename(path).split("-", 1)[0]
        if prefix == "rostest":
            launches["rostest"].append(path)
        else:
            files["rostest" if prefix == "rosunit" else prefix].append(path)

    ok = True
    tot_p = tot_f = tot_s = 0
    for suite in sorted(set(files) | set(expected) | set(launches)):
        paths = files.get(suite, [])
        t = f = e = s = 0
        for p in paths:
            ct, cf, ce, cs = count(p)
            t, f, e, s = t + ct, f + cf, e + ce, s + cs
            if cf or ce:
                report_failed(p, args.results)
        for p in launches.get(suite, []):
            ct, cf, ce, cs = count(p)
            if cf or ce:
                t, f, e = t + cf + ce, f + cf, e + ce
                report_failed(p, args.results)
        n_files = len(launches.get(suite, [])) or len(paths)
        passed = t - f - e - s
        note = ""
        need = expected.get(suite, 0)
        if n_files < need:
            note = f"  <-- expected {need} result files, found {n_files}"
            ok = False
        if t == 0 and need:
            note += "  <-- no test ran"
            ok = False
        if f or e:
            ok = False
        print(f"{suite}: {passed} passed, {f + e} failed, {s} skipped ({n_files} files){note}")
        tot_p, tot_f, tot_s = tot_p + passed, tot_f + f + e, tot_s + s
    print(f"total: {tot_p} passed, {tot_f} failed, {tot_s} skipped")
    return 0 if ok and tot_p > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
