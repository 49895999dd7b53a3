#!/bin/sh
# Rewrites sdk/abi.txt, the record of the SDK headers' hash at the current
# AMFLOW_SDK_ABI_VERSION (see tests/sdk_abi_check.cpp). Run it after bumping
# the version for a change to sdk/include/amflow/. Needs only a C++20
# compiler: no build tree.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"${CXX:-c++}" -std=c++20 -O1 -I"$root/sdk/include" -o "$tmp/sdk_abi_check" \
  "$root/tests/sdk_abi_check.cpp"
"$tmp/sdk_abi_check" "$root" --write
