#!/usr/bin/env python3
"""Re-key trial lines from the demonstration's file SHA-256 to its content digest.

    .venv/bin/python tools/rekey_trials.py DEMO.h5 TRIALS.jsonl [TRIALS.jsonl ...] [--old HEX ...]

Before 2026-12-15 a trial's key held the SHA-256 of the demonstration FILE, which includes the
`created` timestamp, so the same demonstration recorded again never matched the committed lines.
The key now holds `dlomimic.experiments.trials.demo_digest` (the content). Every line of the given
caches whose key names DEMO's file SHA (or one of the --old digests, e.g. of an earlier digest
definition) gets DEMO's content digest instead (in "key" and in "spec"); other lines are left as
they are. The files are rewritten in place (each through a
temporary file and a rename); the number of re-keyed lines is printed per file.
"""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from dlomimic.experiments.trials import demo_digest, file_sha256


def rekey_line(line: bytes, old: set[str], new: str) -> tuple[bytes, bool]:
    if not line.strip():
        return line, False
    record = json.loads(line)
    identity = json.loads(record["key"])
    if identity.get("demo_sha256") not in old:
        return line, False
    identity["demo_sha256"] = new
    record["key"] = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    if isinstance(record.get("spec"), dict):
        record["spec"]["demo_sha256"] = new
    return (json.dumps(record, sort_keys=True, allow_nan=True) + "\n").encode(), True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("demo", type=Path)
    parser.add_argument("caches", type=Path, nargs="+")
    parser.add_argument("--old", action="append", default=[], metavar="HEX",
                        help="another digest to re-key from (repeatable)")
    args = parser.parse_args()
    sha, new = file_sha256(args.demo), demo_digest(args.demo)
    old = {sha, *args.old} - {new}
    print(f"{args.demo}: file SHA-256 {sha[:12]}..., content digest {new[:12]}...")
    for path in args.caches:
        lines = path.read_bytes().splitlines(keepends=True)
        out, changed = [], 0
        for line in lines:
            line, hit = rekey_line(line, old, new)
            out.append(line)
            changed += hit
        if changed:
            tmp = path.with_name(path.name + ".rekey")
            tmp.write_bytes(b"".join(out))
            os.replace(tmp, path)
        print(f"{path}: {changed} of {sum(1 for l in lines if l.strip())} lines re-keyed")


if __name__ == "__main__":
    main()
