# shellcheck shell=bash
# Environment for every rectifier_ros test, demo and ROS process started by the scripts/ wrappers.
# Source it (". scripts/env.sh"); it only exports variables.
#
# DDS must never leave this machine: shared-memory transport only, discovery on localhost only,
# and a per-run ROS domain (1..100, derived from the PID; other engineers use 100..200 by hand).
# Set RECTIFIER_ROS_DOMAIN_ID to choose the domain yourself. The values are those of
# rectifier_ros/testing/dds.py (LOCAL_DDS, RUN_DEFAULTS), which the Python side uses; they are
# written out here so that sourcing this file needs no Python. test/test_skeleton.py checks
# that the two agree.
export FASTDDS_BUILTIN_TRANSPORTS=SHM
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_STATIC_PEERS=
export ROS_DOMAIN_ID="${RECTIFIER_ROS_DOMAIN_ID:-$(( $$ % 100 + 1 ))}"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# Service servers wait up to 2 s (not 100 ms) for the caller's response reader to be matched
# before answering (config/fastdds_services.xml); a profiles file of your own is kept.
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ]; then
  FASTRTPS_DEFAULT_PROFILES_FILE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  FASTRTPS_DEFAULT_PROFILES_FILE+=/config/fastdds_services.xml
fi
export FASTRTPS_DEFAULT_PROFILES_FILE
# One BLAS/OpenMP thread: the machine has 2 cores shared by several runs.
export OPENBLAS_NUM_THREADS=1
export OMP_NUM_THREADS=1
# Figures are files, never windows.
export MPLBACKEND=Agg
