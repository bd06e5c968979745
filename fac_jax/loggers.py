"""Where a run's evaluation rows go besides metrics.csv: TensorBoard (tb/, when tensorboardX
is installed) and, asked for, Weights & Biases (`wandb`; its mode from WANDB_MODE, e.g.
offline). Rows are logged at their frame count; the update's terms are NaN before the first
update (seed frames) and are left out rather than drawn as NaN."""

from __future__ import annotations

import dataclasses
import math
import os
import secrets


def check_wandb() -> None:
    """A clear error, before anything compiles, when W&B logging is asked for without wandb."""
    try:
        import wandb  # noqa: F401
    except ImportError:
        raise ValueError("--wandb needs the wandb package: pip install wandb") from None


@dataclasses.dataclass
class Loggers:
    tb: object = None     # a tensorboardX SummaryWriter
    wandb: object = None  # a wandb Run

    def log(self, row: dict, frames: int) -> None:
        scalars = {k: v for k, v in row.items() if k != "frames" and math.isfinite(v)}
        if self.tb is not None:
            for k, v in scalars.items():
                self.tb.add_scalar(k, v, frames)
            self.tb.flush()
        if self.wandb is not None:
            self.wandb.log(scalars, step=frames)

    def close(self) -> None:
        if self.tb is not None:
            self.tb.close()
        if self.wandb is not None:
            self.wandb.finish()


def open_loggers(out: str, config: dict, *, wandb: bool = False, project: str = "fac-jax",
                 name: str | None = None, resume: bool = False) -> Loggers:
    """TensorBoard into out/tb (if tensorboardX is there); with `wandb`, a W&B run in `project`
    named `name` (default: the folder's name) holding `config`, its files under out/; a
    resumed run continues the W&B run of the same id (the id is kept in out/wandb-id)."""
    logs = Loggers()
    try:
        from tensorboardX import SummaryWriter
        logs.tb = SummaryWriter(os.path.join(out, "tb"))
    except ImportError:
        pass
    if wandb:
        import wandb as wb

        id_path = os.path.join(out, "wandb-id")
        run_id = secrets.token_hex(4)
        if resume and os.path.exists(id_path):
            with open(id_path) as f:
                run_id = f.read().strip() or run_id
        with open(id_path, "w") as f:
            f.write(run_id)
        logs.wandb = wb.init(project=project, name=name or os.path.basename(os.path.abspath(out)),
                             config=config, dir=out, id=run_id, resume="allow")
    return logs
