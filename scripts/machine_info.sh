#!/usr/bin/env bash
# The machine lines every benchmark figure carries (docs/design.md §7): date, commit, CPU, compiler.
echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
echo "compiler: $(${CXX:-c++} --version | head -1); build type Release (-O3, no -march)"
