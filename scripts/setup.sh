#!/usr/bin/env bash
# Idempotent machine setup for composite_nav on Debian 12/13 (run as root).
# Installs the Debian packages and the Python venv the build and tests need;
# prints nothing when everything is already there.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"

APT_PKGS=(
  build-essential cmake catkin python3-catkin-pkg libroscpp-dev libnodeletlib-dev
  libnodeletlib-tools pluginlib-dev libstd-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev
  libnav-msgs-dev libcv-bridge-dev libimage-transport-dev libstd-srvs-dev
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libmrpt-slam-dev libmrpt-maps-dev libopencv-dev libeigen3-dev libgtest-dev googletest
  librostest-dev python3-rospy python3-rostest python3-rosunit python3-roslaunch rosout
  rosbash python3-rosbag python3-std-msgs python3-sensor-msgs python3-geometry-msgs
  python3-nav-msgs python3-numpy python3-venv python3-opencv python3-yaml
  libtf2-ros-dev libtf2-geometry-msgs-dev python3-tf2-ros libdiagnostic-updater-dev
  libtf2-sensor-msgs-dev pybind11-dev python3-pytest python3-matplotlib python3-tqdm
  libbenchmark-dev mrpt-common opencv-doc python3-cv-bridge python3-diagnostic-msgs
  libdiagnostic-msgs-dev libyaml-dev python3-genpy python3-genmsg
  libstd-srvs-dev python3-std-srvs python3-scipy python3-dev python3-numba
  ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-diagnostic-msgs
  ros-message-generation python3-rosgraph python3-rosnode python3-rostopic python3-rosservice
)

missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] apt-get install ${#missing[@]} packages"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  # Some names differ between Debian 12 and 13: install what exists.
  avail=()
  for p in "${missing[@]}"; do
    if apt-cache show "$p" >/dev/null 2>&1; then avail+=("$p"); else echo "[setup] note: no Debian package $p here"; fi
  done
  [ ${#avail[@]} -eq 0 ] || apt-get install -y -qq --no-install-recommends "${avail[@]}" >/dev/null
fi

# Python venv on Debian's interpreter, seeing Debian's rospy/numpy/cv2/cv_bridge.
VENV="$here/.venv"
if [ ! -x "$VENV/bin/python" ]; then
  echo "[setup] creating $VENV"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
if ! "$VENV/bin/python" -c "import rosbags" 2>/dev/null; then
  echo "[setup] pip install rosbags"
  "$VENV/bin/pip" install -q --disable-pip-version-check "rosbags>=0.9,<0.11" 2>&1 | { grep -v "^WARNING: Location" || true; }
fi
