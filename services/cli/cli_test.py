#!/usr/bin/env python3
"""The `sintonia` dispatcher as a process: --version, --help, an unknown command, an unknown
option, a command run from its own directory, and the bash completion (run in bash with COMP_WORDS
set).  usage: cli_test.py <sintonia> <version>"""
import os
import shlex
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
r = run("completion", "bash")
check("completion bash prints a script for `complete -F`", r.returncode == 0 and "complete -F _sintonia sintonia" in r.stdout)
script = r.stdout


def complete(*words):
    """COMPREPLY for the words typed after `sintonia`, the last being the one completed."""
    line = " ".join(shlex.quote(w) for w in (exe, *words))
    program = f'{script}\nCOMP_WORDS=({line}); COMP_CWORD={len(words)}; _sintonia; printf "%s\\n" "${{COMPREPLY[@]}}"'
    return subprocess.run(["bash", "--norc", "--noprofile", "-c", program], capture_output=True, text=True,
                          timeout=60).stdout.split()


check("a command name completes from the dispatcher's table", complete("ga") == ["gains"])
check("every command completes at the first word", all(c in complete("") for c in ("design", "tune", "record")))
check("a command's options complete from its CLI11 App", "--spec" in complete("design", "--sp"))
check("a subcommand completes", complete("record", "in") == ["info"])
check("a subcommand's options complete", complete("record", "info", "--fail") == ["--fail-on-gaps"])
r = run("--complete-words")
commands = [w for w in r.stdout.split() if not w.startswith("-") and w != "completion"]
check("--complete-words lists the table's commands", r.returncode == 0 and "design" in commands and "record" in commands)
here = os.path.dirname(os.path.abspath(exe))
for c in commands:  # every built command answers with its own App's words
    if os.path.exists(os.path.join(here, "sintonia-" + c)):
        r = run(c, "--complete-words")
        check(f"sintonia {c} --complete-words names --help and --version",
              r.returncode == 0 and {"--help", "--version"} <= set(r.stdout.split()))
        r = run(c, "--version")
        check(f"sintonia {c} --version prints 'sintonia-{c} <version>'", r.stdout == f"sintonia-{c} {version}\n")
for f in failures:
    print("FAILED:", f)
sys.exit(1 if failures else 0)
