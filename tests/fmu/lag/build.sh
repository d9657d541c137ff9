#!/usr/bin/env bash
# Rebuilds tests/fmu/lag.fmu from lag.c and modelDescription.xml (needs cc and python3).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/binaries/linux64"
cc -shared -fPIC -O2 -Wall -o "$work/binaries/linux64/lag.so" "$here/lag.c" -lm
cp "$here/modelDescription.xml" "$work/"
(cd "$work" && python3 -m zipfile -c "$here/../lag.fmu" modelDescription.xml binaries)
echo "wrote $here/../lag.fmu"
