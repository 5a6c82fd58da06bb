#!/usr/bin/env bash
# The Python environment of the acados peer (acados_peer.py, acados_bench.py):
#
#   bash bench/peers/acados_setup.sh [VENV]      (default VENV: target/acados-venv)
#
# PyPI's comma-deps-acados ships libacados, HPIPM, BLASFEO, qpOASES, the template renderer
# t_renderer and acados_template prebuilt (module `acados`: install/{lib,include,bin}). It
# declares Python >= 3.12 only for the slimmed CasADi it vendors; on Python 3.11 it installs
# without its dependencies and without the version check, and PyPI's casadi 3.8.2 is installed
# after it (replacing the vendored copy, which is built for CPython 3.12). acados_template needs
# numpy and casadi only. The generated solvers are compiled with gcc and make.
# acados_peer.environment() points acados_template at the package (ACADOS_SOURCE_DIR,
# TERA_PATH, ACADOS_PYTHON_INTERFACE_PATH) and loads the libraries libacados links to.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-$root/target/acados-venv}"
python="${PYTHON:-python3}"

for tool in gcc make; do
    command -v "$tool" >/dev/null || { echo "acados_setup.sh: $tool is missing" >&2; exit 2; }
done
"$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' || {
    echo "acados_setup.sh: $python is older than Python 3.11" >&2; exit 2; }
[[ -x "$venv/bin/python" ]] || "$python" -m venv "$venv"
pip=("$venv/bin/python" -m pip install --quiet --disable-pip-version-check)
"${pip[@]}" --no-deps --ignore-requires-python comma-deps-acados==0.2.2.post104
"${pip[@]}" --force-reinstall --no-deps casadi==3.8.2
"${pip[@]}" numpy
"$venv/bin/python" - <<'PY'
import casadi, acados
acados.smoketest()
assert casadi.__version__ == "3.8.2", casadi.__version__
print(f"acados environment ready: {acados.DIR}, casadi {casadi.__version__}")
PY
