#!/usr/bin/env bash
# Installs the Debian 12 packages tbvgen needs to build, test and run. Idempotent: it asks dpkg
# which packages are missing and calls apt-get only for those (nothing is downloaded when all are
# present). Needs root (or sudo) only when something is missing.
#
#   scripts/install-deps.sh            build + test packages
#   scripts/install-deps.sh --slurm    also the single-node Slurm used by the cluster test
#   scripts/install-deps.sh --check    only report what is missing (exit 1 if anything is)
set -euo pipefail

packages=(
  cmake g++ make pkg-config python3
  libopencv-dev libembree-dev libeigen3-dev libopenimageio-dev openimageio-tools libdraco-dev libtbb-dev
  nlohmann-json3-dev libcli11-dev libyaml-cpp-dev libspdlog-dev libfmt-dev
  liblz4-dev libzstd-dev libturbojpeg0-dev libdeflate-dev libspng-dev libarchive-dev libflatbuffers-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
  python3-torch python3-torchvision python3-pil python3-numpy
)
slurm_packages=(slurmctld slurmd slurm-client munge)

check_only=0
for arg in "$@"; do
  case "$arg" in
    --slurm) packages+=("${slurm_packages[@]}") ;;
    --check) check_only=1 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null || true)
  [[ "$status" == ii* ]] || missing+=("$p")
done

if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi
echo "install-deps.sh: missing packages: ${missing[*]}"
if [[ $check_only -eq 1 ]]; then
  exit 1
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps.sh: run as root (or install sudo)" >&2; exit 1; }
  sudo_cmd=(sudo)
fi

# Package post-install scripts must not start daemons (slurm, munge) on the host.
created_policy=0
if [[ ! -e /usr/sbin/policy-rc.d ]]; then
  printf '#!/bin/sh\nexit 101\n' | "${sudo_cmd[@]}" tee /usr/sbin/policy-rc.d >/dev/null
  "${sudo_cmd[@]}" chmod +x /usr/sbin/policy-rc.d
  created_policy=1
fi
cleanup() { [[ $created_policy -eq 1 ]] && "${sudo_cmd[@]}" rm -f /usr/sbin/policy-rc.d; true; }
trap cleanup EXIT

"${sudo_cmd[@]}" apt-get -o DPkg::Lock::Timeout=900 update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get -o DPkg::Lock::Timeout=900 install -y -qq \
  --no-install-recommends "${missing[@]}"
echo "install-deps.sh: installed ${#missing[@]} package(s)"
