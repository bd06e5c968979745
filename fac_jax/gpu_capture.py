"""CUDA graph capture in `fac sweep` on a GPU: what the sweep changes before JAX starts.

A pixel sweep of four programs in one process died at the fourth program's compile on an
H200 (`CUDA graph capture failed. Warp error: unknown capture stream`, and
`CUDA_ERROR_STREAM_CAPTURE_UNSUPPORTED` in XLA's autotuner); the same program ran in a fresh
process. Two parties capture CUDA graphs on XLA's streams there: XLA itself (command buffers,
on by default) and Warp inside MJX's FFI calls (MJX's default on a GPU is
`JaxCallableGraphMode.WARP`: Warp captures a graph of its kernels on XLA's stream whenever the
buffers' addresses are new, i.e. at every new program). Known failures of that mix:
NVIDIA/warp#1053 (Warp's call inside a graph JAX captures), NVIDIA/warp#782 and
google-deepmind/mujoco_warp#350 (modules a capture uses unloaded during a capture),
google-deepmind/mujoco_warp#425 and #552 (CUDA_ERROR_STREAM_CAPTURE_INVALIDATED mid-training).
The candidate fix turns both off: `--xla_gpu_enable_command_buffer=` (XLA captures no command
buffers) and Warp's graph mode NONE (Warp launches its kernels on XLA's stream, capturing
nothing). Unproven on a GPU, and not timed (Warp then launches its kernels from the host at
every physics call), so it is off unless `FAC_GPU_CAPTURE_FIX=1`; one process per program
(`experiments/gpu/sweep.sh`) avoids the failure meanwhile. `experiments/gpu/many_programs.sh`
is the test.
"""

from __future__ import annotations

import ctypes
import os
from collections.abc import Mapping, MutableMapping

ON = "FAC_GPU_CAPTURE_FIX"          # "1": turn XLA's and Warp's graph capture off
GRAPH_MODE = "FAC_WARP_GRAPH_MODE"  # read by mjx_envs.base.warp_graph_mode
COMMAND_BUFFER = "--xla_gpu_enable_command_buffer"


def capture_env(environ: Mapping[str, str]) -> dict[str, str]:
    """The environment variables to set (name -> value) for the candidate fix: XLA's command
    buffers off (appended to the user's XLA_FLAGS) and Warp's graph mode NONE. A setting the
    user made of either is kept; without `FAC_GPU_CAPTURE_FIX=1` it changes nothing."""
    if environ.get(ON, "0") != "1":
        return {}
    changes = {}
    flags = environ.get("XLA_FLAGS", "")
    if COMMAND_BUFFER not in flags:
        changes["XLA_FLAGS"] = f"{flags} {COMMAND_BUFFER}=".strip()
    if not environ.get(GRAPH_MODE):
        changes[GRAPH_MODE] = "NONE"
    return changes


def has_cuda_driver() -> bool:
    """Whether this machine has a CUDA driver (loads libcuda; starts no JAX backend)."""
    for lib in ("libcuda.so.1", "libcuda.so"):
        try:
            ctypes.CDLL(lib)
            return True
        except OSError:
            pass
    return False


def on_gpu(environ: Mapping[str, str], cuda: bool) -> bool:
    """Whether JAX will run on the GPU: a CUDA driver, and JAX_PLATFORMS not CPU only."""
    platforms = environ.get("JAX_PLATFORMS", "")
    return cuda and platforms.strip().lower() not in ("cpu",)


def apply(environ: MutableMapping[str, str] | None = None, cuda: bool | None = None
          ) -> dict[str, str]:
    """Sets `capture_env`'s changes in `environ` (default: os.environ) on a GPU machine (none
    elsewhere); -> the changes. Call before JAX starts its GPU backend (XLA reads XLA_FLAGS
    once)."""
    environ = os.environ if environ is None else environ
    if not on_gpu(environ, has_cuda_driver() if cuda is None else cuda):
        return {}
    changes = capture_env(environ)
    environ.update(changes)
    return changes
