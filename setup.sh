#!/usr/bin/env bash
# One-command set-up for grasplat.
#   bash setup.sh repro   install everything, then run the whole pipeline (dvc repro) and say where the report is
#   bash setup.sh test    install everything, then run the full test suite on every core (GRASPLAT_TEST_WORKERS=0: one process)
#   bash setup.sh study   install everything, then run the study (study/, 110 objects), timing each stage
#   bash setup.sh         install only
# As root with apt-get, missing system packages (OSMesa, EGL, GL, g++ for the CPU rasteriser) are installed first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

TORCH_SPEC="${GRASPLAT_TORCH:-torch==2.13.0}"   # CPU build; set GRASPLAT_TORCH for another build
SYSTEM_PACKAGES=(libosmesa6 libegl1 libgl1 libxrender1 libusb-1.0-0 g++)

install_system_packages() {
  command -v apt-get >/dev/null 2>&1 || return 0
  [ "$(id -u)" = 0 ] || { echo "setup: not root, skipping system packages (${SYSTEM_PACKAGES[*]})"; return 0; }
  local missing=()
  for pkg in "${SYSTEM_PACKAGES[@]}"; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing system packages: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

pick_python() {
  for candidate in "${PYTHON:-}" python3.11 python3; do
    [ -n "$candidate" ] && command -v "$candidate" >/dev/null 2>&1 && { echo "$candidate"; return; }
  done
  echo "setup: no python3.11 or python3 on PATH" >&2; exit 1
}

make_venv() {
  local py; py="$(pick_python)"
  if [ ! -x .venv/bin/python ]; then
    if ! "$py" -m venv .venv 2>/dev/null; then
      [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null && apt-get install -y -qq python3-venv >/dev/null
      rm -rf .venv && "$py" -m venv .venv
    fi
  fi
  local stamp; stamp="$(cat requirements.txt constraints.txt | sha256sum | cut -c1-16) $TORCH_SPEC"
  if [ "$(cat .venv/.grasplat-installed 2>/dev/null)" != "$stamp" ]; then
    echo "setup: installing Python packages into .venv (torch first, so nothing pulls a CUDA build)"
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q --no-compile "$TORCH_SPEC"
    .venv/bin/python -m pip install -q --no-compile -r requirements.txt -c constraints.txt
    .venv/bin/python -m pip install -q --no-compile --no-deps pyrender==0.1.45
    echo "$stamp" > .venv/.grasplat-installed
  fi
}

report_path() {  # the report named in a params file (default params.yaml)
  python -c 'import sys; from pipeline.core.params import load_sections as l; print(l(("report",), [], sys.argv[1])["report"]["out_file"])' "${1:-params.yaml}"
}

install_system_packages
make_venv
# the environment by its real path: a symlinked .venv (the end-to-end test's) then shares the C++ kernel's build
# with the environment it links to (pipeline/splat/cpu.py) instead of compiling its own
VENV="$(cd .venv && pwd -P)"
export PATH="$VENV/bin:$PATH" VIRTUAL_ENV="$VENV"
export DVC_NO_ANALYTICS=1
# Python's default: a module's bytecode is cached the first time it is imported, so the few thousand modules the
# pipeline imports are compiled once and the other twenty thousand installed ones never (pip ran with --no-compile);
# the caches sit in .venv and in __pycache__ folders, which git and DVC ignore
unset PYTHONDONTWRITEBYTECODE

case "${1:-}" in
  repro) dvc repro && echo "setup: the report is at $PWD/$(report_path)" ;;
  study) python -m tools.study --check
         python -m tools.stage_times study/stage_times.json --cwd study -- dvc repro
         mkdir -p study/published && cp study/metrics/table1.json study/published/table1.json  # the default's report shows it
         echo "setup: the study's report is at $PWD/study/$(report_path study/params.yaml)" ;;
  test) workers="${GRASPLAT_TEST_WORKERS:-$(python -m tests.workers)}"  # the CPUs usable here, one per 3 GiB
        python -m pytest -n "$workers" --dist loadfile --no-loadscope-reorder ;;
  "") echo "setup: done; activate with 'source .venv/bin/activate'" ;;
  *) echo "usage: bash setup.sh [repro|test|study]" >&2; exit 2 ;;
esac
