#!/usr/bin/env bash
# The Python readers of tests/dumps.rs: a virtual environment with VTK's and OVITO's PyPI
# wheels, made once in ${GRANRESP_VENV:-$HOME/.cache/granresp/venv} and reused while its
# imports work (pip's own cache makes a re-creation cheap). Prints the python to use.
set -euo pipefail
venv="${GRANRESP_VENV:-$HOME/.cache/granresp/venv}"
if ! "$venv/bin/python" -c "import vtk, ovito" >/dev/null 2>&1; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "vtk==9.7.2" "ovito==3.17.2" >&2
fi
echo "$venv/bin/python"
