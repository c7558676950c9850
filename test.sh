#!/usr/bin/env bash
# vsatctl's test command (the README names it; .ci/run calls it):
#  1. installs the Debian packages of .ci/system-packages that are missing (as root, or with
#     sudo); where neither is possible it names them, and the tests that need them skip with
#     that reason,
#  2. builds .venv from this checkout (pip install -e '.[test]'),
#  3. runs pytest (arguments pass through: ./test.sh -k firmware -x).
set -euo pipefail
cd "$(dirname "$0")"

mapfile -t want < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' .ci/system-packages | grep -v '^$' || true)

missing_of() {
  local p out=()
  for p in "$@"; do
    dpkg -s "$p" >/dev/null 2>&1 || out+=("$p")
  done
  echo "${out[@]:-}"
}

if command -v dpkg >/dev/null 2>&1; then
  read -r -a missing <<<"$(missing_of "${want[@]}")"
else
  missing=("${want[@]}")
fi

if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  can_install=1
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
      sudo_cmd="sudo -n"
    else
      can_install=0
    fi
  fi
  if [ "$can_install" = 1 ] && command -v apt-get >/dev/null 2>&1; then
    echo "test.sh: installing ${missing[*]}"
    $sudo_cmd apt-get update -qq
    $sudo_cmd env DEBIAN_FRONTEND=noninteractive \
      apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    read -r -a missing <<<"$(missing_of "${missing[@]}")"
  fi
  if [ ${#missing[@]} -gt 0 ]; then
    echo "test.sh: cannot install the Debian packages ${missing[*]} (not root, no sudo);" \
      "the tests that need them skip. Install them with: sudo apt-get install ${missing[*]}" >&2
  fi
fi
export VSATCTL_MISSING_PACKAGES="${missing[*]:-}"

[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/pip install -q -e '.[test]'
PYTHONPATH="$PWD/.ci${PYTHONPATH:+:$PYTHONPATH}" .venv/bin/python -m pytest -p missing_packages "$@"
