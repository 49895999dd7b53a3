#!/usr/bin/env bash
# Installs every Debian 12 package amflow needs. Idempotent and non-interactive;
# run as root (or through sudo). Packages already present are skipped, so a
# second run costs a dpkg query and nothing else.
set -euo pipefail

# libopenblas0-serial: libtorch's BLAS through Debian's alternatives. Without
# it libtorch falls back to ATLAS's generic build, and one policy inference
# takes twice as long (docs/benchmarks.md). The serial build, because the
# engine gives libtorch one thread per node and a threaded BLAS would start
# its own pool on every core.
#
# slurm-wlm (slurmctld, slurmd, slurm-client: sbatch, squeue, scancel,
# scontrol, sinfo, srun) and munge: the one-node cluster the Slurm executor's
# tests start and stop (scripts/slurm_cluster.sh, docs/slurm.md).
#
# clang (clang++), clang-14 and libclang-rt-14-dev (libclang_rt.fuzzer, the
# ASan/UBSan runtimes): the libFuzzer targets (scripts/fuzz.sh, fuzz/), which
# CI runs after the tests. llvm-14 (a dependency of clang-14) brings
# llvm-symbolizer for the sanitizers' stack traces.
#
# libpcl-dev: point clouds as PCD and PLY (plugins/pcl_io: the real-scan
# test's reader, the LIO map's `pcd_writer`, the cloud fuzz target). Only in
# `all`: with VTK, Qt and Boost's every library it is about 280 packages and
# 1 GB, and the main job does not need it (CMake skips pcl_io without it).
# pcl-tools (one package more): pcl_viewer, pcl_pcd2ply and the other
# command-line tools, to open and check a saved map by hand.
#
# ROS 1 (Debian's own packages, 1.15/1.16; docs/ros.md): the ros_bridge
# plugin's converter library and bag helpers (libroscpp-dev, librosbag-dev,
# the message packages: sensor, nav, geometry, tf2 for /tf, rosgraph for
# /clock), libjpeg and libpng for CompressedImage without OpenCV, ros-core
# (roscore, which the live tests' ctest fixture starts and stops, and the
# tools they check the bridge with: rosbag record/play, rostopic, roslaunch,
# rospy), and the independent reader and writer its
# tests check bags with (python3-rosbag and the python3-*-msgs classes,
# under /usr/bin/python3). Only in `all`: the main job does not need ROS,
# and ros_bridge is built only when CMake finds these.
#
# libqhull-dev: Debian's MuJoCo CMake package lists /usr/include/libqhull_r
# among mujoco::mujoco's include folders without depending on the package
# that provides it; without it CMake's generate step fails (PCL used to bring
# it in).
#
# libopencv-videoio-dev, libopencv-imgproc-dev: the episode video (`amflow
# run --video`, OpenCV's VideoWriter through FFmpeg). Only these modules,
# not libopencv-dev (every module, VTK's among them); the libraries
# themselves come with libtorch's dependencies anyway. The camera_opencv
# plugin reads cameras and video files through the same two modules.
#
# ffmpeg (only in `all`): the independent writer of the video files the
# camera_opencv tests play (lavfi test patterns of known colours), so that
# the reader is not checked only against OpenCV's own writer.
#
# Two sets. `main` is what building amflow and running its main job needs
# (scripts/quickstart.sh): the compilers, the libraries amflow links, GTest
# and Google Benchmark (small; CMake's configure looks for them), matplotlib
# for the run's plots and graphviz for `amflow graph | dot`; libjxl, Blosc
# and libzip for `amflow import umi`. `all` (the default; scripts/test.sh and
# CI) adds what only the tests and tools use: SciPy, h5py, zarr and cjxl
# (independent references and writers), the Slurm cluster, the fuzzing
# toolchain.
#   scripts/install_deps.sh [main|all]      (or AMFLOW_DEPS=main)
SET=${1:-${AMFLOW_DEPS:-all}}
MAIN_PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libyaml-cpp-dev libboost-dev libboost-filesystem-dev
  libcli11-dev nlohmann-json3-dev
  libsqlite3-dev sqlite3
  libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libmujoco-dev libqhull-dev libosmesa6-dev
  libceres-dev
  libtorch-dev
  libopenblas0-serial
  libhdf5-dev
  zlib1g-dev
  libjxl-dev libblosc-dev libzip-dev
  libopencv-videoio-dev libopencv-imgproc-dev
  python3-matplotlib
  graphviz
)
TEST_PACKAGES=(
  python3-scipy
  python3-h5py
  python3-zarr libjxl-tools
  slurm-wlm munge
  clang clang-14 libclang-rt-14-dev llvm-14
  libpcl-dev pcl-tools
  libroscpp-dev librosbag-dev ros-core libjpeg-dev libpng-dev
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libtf2-msgs-dev libros-rosgraph-msgs-dev
  python3-rosbag python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-tf2-msgs
  python3-rosgraph-msgs
  ffmpeg
)
case "$SET" in
  main) PACKAGES=("${MAIN_PACKAGES[@]}") ;;
  all) PACKAGES=("${MAIN_PACKAGES[@]}" "${TEST_PACKAGES[@]}") ;;
  *) echo "install_deps: unknown set '$SET'; sets: main, all" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages of set '$SET' present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install_deps: done"
