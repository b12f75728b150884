#!/usr/bin/env bash
# Installs what funnelfc needs on a Debian 12 machine. Safe to run again: packages already present are skipped.
# Usage: tools/setup.sh            (host build: SITL, tests, benchmarks, plots)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev zlib1g-dev
  python3 python3-matplotlib python3-numpy
  libfastrtps-dev libfastcdr-dev libasio-dev libtinyxml2-dev fastddsgen default-jre-headless
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  clang-format clang-tidy
  # Campaign engines: GNU parallel (funnel-campaign --engine parallel) and Slurm with its authentication (--engine
  # slurm; tools/slurm_single_node.sh runs a single-node cluster of them for the tests, without systemd).
  parallel slurm-wlm munge
  # The sanitizer and fuzz builds (presets asan, tsan): clang 14, its runtime libraries (libclang_rt.asan, .tsan,
  # .ubsan and .fuzzer, the libFuzzer engine) and llvm-symbolizer for the reports' stacks (package llvm puts it
  # in PATH under the name the sanitizers look for).
  clang-14 libclang-rt-14-dev llvm-14 llvm
  # DDS Security material: made by the openssl command (tools/dds_security_setup.sh), checked with libcrypto
  # (sim_host/dds/src/security.cpp).
  openssl libssl-dev
  # ROS 2's interface tools, to parse and translate ros2/funnelfc_msgs (tests/ros2): Debian's python3-rosidl
  # does not pull in what its translators import (catkin_pkg, em), so those are named too.
  rosidl-tools python3-rosidl python3-catkin-pkg python3-empy
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

if [[ $(id -u) -ne 0 ]]; then
  echo "setup: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
