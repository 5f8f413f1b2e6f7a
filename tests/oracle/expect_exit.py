#!/usr/bin/env python3
"""Run a command and pass only if it exits with the expected status and (optionally) its output
matches a regular expression. Used by the oracle's negative tests: compare.py must exit 1 (a
mismatch found), not 0 (it missed the regression) and not 2 (it failed to run), and must name the
core the regression was injected into.

Usage: expect_exit.py STATUS [--match REGEX]... -- COMMAND [ARGS...]
"""
import re
import subprocess
import sys


def main(argv):
    if "--" not in argv:
        print(__doc__, file=sys.stderr)
        return 2
    split = argv.index("--")
    opts, cmd = argv[:split], argv[split + 1:]
    if not opts or not cmd:
        print(__doc__, file=sys.stderr)
        return 2
    expected = int(opts[0])
    patterns = []
    rest = opts[1:]
    while rest:
        if rest[0] == "--match" and len(rest) > 1:
            patterns.append(rest[1])
            rest = rest[2:]
        else:
            print("expect_exit.py: unknown option %r" % rest[0], file=sys.stderr)
            return 2
    p = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(p.stdout)
    sys.stderr.write(p.stderr)
    ok = True
    if p.returncode != expected:
        print("expect_exit.py: FAIL: exit status %d, expected %d" % (p.returncode, expected))
        ok = False
    for pat in patterns:
        if not re.search(pat, p.stdout + p.stderr, re.MULTILINE):
            print("expect_exit.py: FAIL: output does not match %r" % pat)
            ok = False
    if ok:
        print("expect_exit.py: ok: exit status %d as expected%s" %
              (expected, "".join(", output matches %r" % pat for pat in patterns)))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
