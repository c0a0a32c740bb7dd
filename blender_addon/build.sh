#!/usr/bin/env bash
# Kept for muscle memory: the build is blender_addon/build.py (see its docstring).
exec python3 "$(dirname "$0")/build.py" "$@"
