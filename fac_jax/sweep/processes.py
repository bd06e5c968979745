"""Multi-process sweeps through `jax.distributed`: every process expands the same grid, and runs
its contiguous share of every program on its own local devices (runs are independent, so no
array spans hosts and training needs no cross-host collective). The processes meet at barriers
only: once each has found the runs still missing (they must agree) and at the end, when process 0
writes summary.csv, the figure and report.md. `--out` must be a folder every process sees
(NFS, Lustre, a GCS/S3 mount); that is checked before anything compiles.

    # on each of N hosts (SLURM / Open MPI / TPU pods: `--distributed` finds these itself)
    fac sweep policy-noise --coordinator HOST0:1234 --num-processes N --process-id I \\
        --out /shared/sweeps/pn
"""

from __future__ import annotations

import hashlib
import os
import secrets
import socket

import jax
import numpy as np
from jax.experimental import multihost_utils


def initialize(coordinator: str | None = None, num_processes: int | None = None,
               process_id: int | None = None, auto: bool = False) -> None:
    """Starts `jax.distributed` (before any JAX computation). Either all three of coordinator,
    num_processes and process_id, or `auto` (the cluster's environment says them)."""
    given = [coordinator is not None, num_processes is not None, process_id is not None]
    if any(given) and not all(given):
        raise ValueError("multi-process sweeps need all of --coordinator, --num-processes and "
                         "--process-id (or --distributed to read them from the cluster)")
    if all(given):
        if ":" not in coordinator:
            raise ValueError(f"--coordinator takes HOST:PORT, got {coordinator!r}")
        if num_processes < 1 or not 0 <= process_id < num_processes:
            raise ValueError(f"--process-id must be in [0, {num_processes}) and "
                             f"--num-processes >= 1; got {process_id} of {num_processes}")
        jax.distributed.initialize(coordinator, num_processes=num_processes,
                                   process_id=process_id)
    elif auto:
        jax.distributed.initialize()


def barrier(name: str) -> None:
    if jax.process_count() > 1:
        multihost_utils.sync_global_devices(name)


def _all(flag: bool) -> bool:
    """True only when every process says True (every process gets the same answer)."""
    if jax.process_count() == 1:
        return flag
    return bool(np.all(multihost_utils.process_allgather(np.array([flag]))))


def check_shared_out(out: str) -> None:
    """Each process leaves a token in out/.processes; every process must see all of them."""
    count = jax.process_count()
    if count == 1:
        return
    nonce = int(multihost_utils.broadcast_one_to_all(np.array([secrets.randbits(31)]))[0])
    folder = os.path.join(out, ".processes")
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, str(jax.process_index())), "w") as f:
        f.write(f"{nonce} {socket.gethostname()} {os.getpid()}\n")
    barrier("fac-sweep-tokens")
    seen = 0
    for i in range(count):
        try:
            with open(os.path.join(folder, str(i))) as f:
                seen += f.read().split()[0] == str(nonce)
        except (OSError, IndexError):
            pass
    if not _all(seen == count):
        raise ValueError(f"--out {out} is not one folder shared by all {count} processes "
                         f"(process {jax.process_index()} sees {seen} of their tokens); "
                         "multi-process sweeps need --out on a shared filesystem")


def check_same_todo(names: list[str]) -> None:
    """Every process must have found the same missing runs (else shares would overlap)."""
    if jax.process_count() == 1:
        return
    digest = hashlib.sha1("\n".join(names).encode()).digest()[:8]
    mine = np.frombuffer(digest, np.uint8)
    every = np.asarray(multihost_utils.process_allgather(mine))
    if not (every == every[0]).all():
        raise ValueError("processes disagree on which runs are missing (was a sweep on the same "
                         "--out still writing?); restart every process")
