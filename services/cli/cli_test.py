#!/usr/bin/env python3
"""The `sintonia` dispatcher as a process: --version, --help, an unknown command, an unknown
option, and a command run from its own directory.  usage: cli_test.py <sintonia> <version>"""
import subprocess
import sys

exe, version = sys.argv[1], sys.argv[2]


def run(*args):
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=30)


failures = []


def check(what, ok):
    if not ok:
        failures.append(what)


r = run("--version")
check("--version prints 'sintonia <version>' and exits 0", r.returncode == 0 and r.stdout == f"sintonia {version}\n")
r = run("--help")
check("--help lists the commands on stdout and exits 0",
      r.returncode == 0 and all(f"  {c}" in r.stdout for c in ("design", "tune", "gains", "record")))
r = run("nope")
check("an unknown command exits 127 naming it", r.returncode == 127 and "unknown command 'nope'" in r.stderr)
r = run("--frobnicate")
check("an unknown option exits 2 naming it", r.returncode == 2 and "unknown option '--frobnicate'" in r.stderr)
r = run()
check("no command prints the usage to stderr and exits 2", r.returncode == 2 and r.stderr.startswith("usage: sintonia"))
r = run("design", "--help")
check("sintonia design --help runs sintonia-design", r.returncode == 0 and "usage: sintonia design" in r.stdout)
for f in failures:
    print("FAILED:", f)
sys.exit(1 if failures else 0)
