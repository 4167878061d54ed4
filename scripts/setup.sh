#!/usr/bin/env bash
# Set up a fresh machine for Apprentice: system packages, then a virtual environment in .venv
# with the project and every optional extra installed. Safe to run again: it skips what is done.
set -euo pipefail
cd "$(dirname "$0")/.."

# System libraries: espeak-ng (speech synthesis), OSMesa (offscreen MuJoCo rendering), sox (audio
# tools), sphinxtrain, sphinxbase-utils and pocketsphinx (the tools of speaker enrolment), and
# PortAudio (microphone and loudspeaker, through ALSA).
APT_PACKAGES=(espeak-ng libosmesa6 sox sphinxtrain sphinxbase-utils pocketsphinx libportaudio2)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing system packages: ${missing[*]}"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    echo "setup: creating .venv with $($PYTHON --version)"
    $PYTHON -m venv .venv
fi
stamp=.venv/.setup-stamp
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "setup: installing the project and its extras into .venv"
    .venv/bin/python -m pip install -q --upgrade pip
    # movement_primitives (a benchmark peer) builds its Cython integrator only when Cython and
    # numpy are importable at build time, so install those first and build it without isolation.
    .venv/bin/python -m pip install -q "cython==3.3.2" "numpy==2.4.6" "setuptools>=68" wheel
    .venv/bin/python -m pip install -q --no-build-isolation "movement-primitives==0.9.1"
    .venv/bin/python -m pip install -q -e ".[peers,server,dev,audio]"
    touch "$stamp"
fi
echo "setup: done"
