"""Why FAC with paper-like priors stays at 0.0 on door-open pixels while state runs solve it
(3 of 3 seeds at 90k frames, `results/gpu/h100-2026-12-24/state/main/`): the `main` grid's FAC
(`weak` policy prior, pixel VIP value prior, ground-truth success) with one thing swapped at a
time, one seed each, 100k frames, evaluated every 10k. Each run's metrics.csv and terms.png
carry the per-term metrics (the reward's parts, L_reg's and L_succ's pulls, Q and its targets).

    fac sweep experiments/grids/door_open_swaps.py --out sweeps/door-open-swaps
    PARALLEL=4 TIME_LIMIT=540 bash experiments/gpu/sweep.sh DIR experiments/grids/door_open_swaps.py

Pixel runs need a GPU at this size; the state run is the reference the others are read against.
"""

from fac_jax.sweep import Grid, Variant

PIXELS = {"obs_type": "pixels"}
MAIN = {"prior.policy": "weak", "prior.value": "vip", "prior.success": "ground_truth"}


def swap(name: str, **changes) -> Variant:
    """The main FAC on pixels with `changes` (dotted config fields, `.` written `__`)."""
    o = PIXELS | MAIN | {k.replace("__", "."): v for k, v in changes.items()}
    return Variant(name, overrides=o)


GRID = Grid(
    "door-open-swaps", (
        swap("main (weak + vip)"),
        swap("oracle value", prior__value="oracle"),
        swap("state VIP value", prior__value="vip-state"),
        swap("expert policy", prior__policy="expert"),
        swap("expert + oracle", prior__policy="expert", prior__value="oracle"),
        swap("state obs (weak + vip-state)", obs_type="state", prior__value="vip-state"),
    ),
    tasks=("door-open",), seeds=1, frames=100_000, base={"eval_every_frames": 10_000},
    description="door-open: the main FAC on pixels with one prior, or the observations, swapped")
