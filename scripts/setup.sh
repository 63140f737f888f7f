#!/usr/bin/env bash
# Installs the Debian 12 packages so3nmpc needs, skipping those already present.
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config libeigen3-dev libgtest-dev libgmock-dev
      libbenchmark-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev coinor-libipopt-dev
      python3 python3-matplotlib python3-numpy)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
