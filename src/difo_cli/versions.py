"""Package versions, the CPU's kernel class and vendor, and the git revision, recorded with every
dataset and run: floating-point results repeat bit for bit only within one torch build, one CPU
capability (AVX2, AVX512, ...) and one CPU vendor."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path

import torch

_PACKAGES = ("difo-cli", "torch", "numpy", "stable-baselines3", "gymnasium", "gymnasium-robotics",
             "mujoco", "minari", "pydantic")


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    out["cpu"] = torch.backends.cpu.get_cpu_capability()
    out["cpu_vendor"] = cpu_vendor()
    return out


def cpu_vendor() -> str:
    """AMD's and Intel's AVX-512 kernels round differently under the same torch capability."""
    cpuinfo = Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    vendors = [line.split(":", 1)[1].strip() for line in lines if line.startswith("vendor_id")]
    return vendors[0] if vendors else "unknown"


def git_revision(where: Path | None = None) -> str | None:
    """``<commit>`` or ``<commit>-dirty``; None outside a git checkout."""
    cwd = where or Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return f"{rev}-dirty" if dirty else rev
