#!/usr/bin/env bash
# Install a software Vulkan driver (Mesa lavapipe >= 24.3) only where SAPIEN finds no rendering device.
# Why: ManiSkill builds render materials even for state observations, and SAPIEN accepts lavapipe only
# from Mesa 24.3 (it needs VK_KHR_external_semaphore_fd and VK_KHR_external_memory_fd).
set -euo pipefail
PY="${1:-python3}"
if "$PY" - <<'PY' 2>/dev/null; then
import sapien, sys
summary = str(sapien.render.get_device_summary())
sys.exit(0 if ("Supported = 1" in summary or "supported: 1" in summary.lower() or "Supported: 1" in summary) else 1)
PY
  echo "setup_vulkan: a supported Vulkan device is already present"
  exit 0
fi
if [ "$(id -u)" != "0" ]; then
  echo "setup_vulkan: no supported Vulkan device and not root; install mesa-vulkan-drivers >= 24.3 by hand" >&2
  exit 1
fi
if ! dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | grep -qE '^(2[5-9]|24\.[3-9])'; then
  src=/etc/apt/sources.list.d/debian.sources
  if [ -f "$src" ] && grep -q bookworm "$src" && [ ! -f /etc/apt/sources.list.d/backports.sources ]; then
    sed -n '1,/^$/p' "$src" | sed 's/^Suites:.*/Suites: bookworm-backports/' > /etc/apt/sources.list.d/backports.sources
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  if [ -f /etc/apt/sources.list.d/backports.sources ]; then
    apt-get install -y -q -t bookworm-backports mesa-vulkan-drivers libvulkan1
  else
    apt-get install -y -q mesa-vulkan-drivers libvulkan1
  fi
fi
echo "setup_vulkan: installed $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)"
