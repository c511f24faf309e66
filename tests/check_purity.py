#!/usr/bin/env python3
"""Fails when a pure core reaches DDS, threads or clocks.

For every source compiled from a pure folder (compile_commands.json), asks the compiler for the
full include graph (-M) and rejects any Fast DDS / Cyclone DDS header, and any direct include of
<thread>, <mutex>, <chrono>, <condition_variable> or <future> in the folder's own files.

usage: check_purity.py <build-dir> <source-dir> <pure folder>...
"""
import json
import re
import shlex
import subprocess
import sys

VENDOR = re.compile(r"/(fastdds|fastrtps|fastcdr|dds|ddsc|ddsrt|ddsi)/")
BANNED = re.compile(r'^\s*#\s*include\s*<(thread|mutex|chrono|condition_variable|future|stop_token)>', re.M)


def main(build, source, folders):
    commands = json.load(open(f"{build}/compile_commands.json"))
    prefixes = [f"{source}/{f.rstrip('/')}/" for f in folders]
    checked, problems = 0, []
    for entry in commands:
        path = entry["file"]
        if not any(path.startswith(p) for p in prefixes):
            continue
        args = shlex.split(entry["command"]) if "command" in entry else entry["arguments"]
        cut = []
        skip = False
        for a in args:
            if skip:
                skip = False
                continue
            if a in ("-o", "-MF", "-MT", "-MQ"):
                skip = True
                continue
            if a in ("-c", "-MD", "-MMD"):
                continue
            cut.append(a)
        deps = subprocess.run(cut + ["-M", "-MG"], cwd=entry["directory"], capture_output=True, text=True)
        if deps.returncode != 0:
            problems.append(f"{path}: dependency scan failed: {deps.stderr.strip()[:300]}")
            continue
        checked += 1
        for dep in deps.stdout.replace("\\\n", " ").split()[1:]:
            if VENDOR.search(dep):
                problems.append(f"{path}: reaches vendor header {dep}")
                break
    for prefix in prefixes:
        for f in subprocess.run(["git", "-C", source, "ls-files", prefix[len(source) + 1:]], capture_output=True,
                                text=True).stdout.split():
            if f.endswith((".h", ".cc", ".hpp", ".cpp")) and "/test" not in f:
                m = BANNED.search(open(f"{source}/{f}", encoding="utf-8").read())
                if m:
                    problems.append(f"{f}: includes <{m.group(1)}>; pure cores have no threads or clocks")
    for p in problems:
        print("IMPURE", p)
    print(f"checked {checked} translation units in {', '.join(folders)}")
    if checked == 0:
        print("no translation unit found: the folder list or compile_commands.json is wrong")
        return 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3:]))
