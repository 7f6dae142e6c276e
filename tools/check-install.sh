#!/usr/bin/env bash
# Runs the README's offline install (the block after `<!-- offline-install -->`) as written, in a
# fresh clone of HEAD and a fresh venv, then the installed command. Slow: pip compiles the C++
# module (about 5 minutes on 2 cores). Called by .ci/run; tests/python/test_package.py runs the
# same lines with `pip --dry-run`.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git clone -q "$repo" "$work/dlomimic"
cd "$work/dlomimic"
# The documented commands, one per line (comments dropped).
sed -n '/<!-- offline-install -->/,/^```$/p' README.md | sed -n '/^```sh$/,/^```$/p' | sed '1d;$d' \
  | sed 's/#.*//' | grep -v '^[[:space:]]*$' > "$work/install.sh"
echo "check-install: running the README's offline install:"; sed 's/^/  /' "$work/install.sh"
PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1 bash -euo pipefail "$work/install.sh"
venv/bin/dlomimic --version
venv/bin/dlomimic plan missing.h5 && exit 1 || test $? -eq 2   # one-line error, status 2
echo "check-install: ok"
