"""Setting a run's config from a command line, one way for every entry point (`fac train`,
`fac sweep`, `fac bench train`, the experiment scripts): a config field is a flag generated
from `fac_jax.config.TrainConfig` (`--agent.hidden-dim 256`, parsed by tyro) or a `--set
agent.hidden_dim=256` item (the spelling of grid files); two settings of one field that
disagree are an error naming both. Nothing here loads JAX, MuJoCo or Warp, and nothing here
checks the values (`fac_jax.config.validate` does, as `make_train` does first).

    p = argparse.ArgumentParser(); add_set_argument(p); args, rest = p.parse_known_args()
    cfg = settle(TrainConfig(task="door-open"), rest, args.set, prog="my-script")
"""

from __future__ import annotations

import argparse
import dataclasses

from fac_jax import config as C

FIELDS_HELP = ("config fields: `--set PATH=VALUE ...` (e.g. agent.hidden_dim=256) or the flags "
               "of `fac train --help` (e.g. --agent.hidden-dim 256); both name TrainConfig's "
               "fields, and two settings of one field must agree")


def add_set_argument(parser: argparse.ArgumentParser, help: str = FIELDS_HELP) -> None:
    parser.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE", help=help)


def flat(cfg, prefix: str = "") -> dict:
    """A config as {dotted path: value}."""
    out = {}
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        if dataclasses.is_dataclass(v):
            out |= flat(v, f"{prefix}{f.name}.")
        else:
            out[f"{prefix}{f.name}"] = v
    return out


def parse_flags(rest: list[str], base: C.TrainConfig, prog: str,
                description: str | None = None) -> C.TrainConfig:
    """`base` with the config flags in `rest` applied (tyro; `--help` among them prints every
    field and exits)."""
    import tyro

    return tyro.cli(C.TrainConfig, default=base, args=rest, prog=prog, description=description)


def field_flags(rest: list[str], base: C.TrainConfig, prog: str,
                description: str | None = None) -> dict:
    """The config flags in `rest` as {dotted path: value}: the fields they change from `base`."""
    if not rest:
        return {}
    for item in rest:  # a renamed field's old flag: name the new one, not tyro's long usage
        flag = item.split("=", 1)[0]
        for old, new in C.RENAMED.items():
            if flag == "--" + old.replace("_", "-"):
                raise ValueError(f"{flag} is now --{new.replace('_', '-')}")
    before, after = flat(base), flat(parse_flags(rest, base, prog, description))
    return {k: v for k, v in after.items() if v != before[k]}


def merge(flags: dict, sets: dict) -> dict:
    """Config flags and --set items as one override dict; a field given both ways with
    different values is a ValueError naming both."""
    for k in flags.keys() & sets.keys():
        if flags[k] != sets[k]:
            raise ValueError(f"--{k.replace('_', '-')} {flags[k]!r} and --set {k}={sets[k]!r} "
                             "disagree; give one")
    return flags | sets


def overrides(rest: list[str], sets: list[str], base: C.TrainConfig, prog: str,
              description: str | None = None) -> dict:
    """A command's config flags (`rest`) and `--set` items, merged, as {dotted path: value}.
    `description`: the text of `--help`."""
    return merge(field_flags(rest, base, prog, description), C.parse_sets(sets))


def settle(base: C.TrainConfig, rest: list[str], sets: list[str], prog: str,
           description: str | None = None) -> C.TrainConfig:
    """`base` with a command line's config flags and `--set` items applied: the config an
    entry point runs. An unknown field, a value of the wrong type or two settings that
    disagree is a ValueError; the values themselves are checked where the config is used
    (`make_train`, or `fac_jax.config.validate`)."""
    return C.replace_paths(base, overrides(rest, sets, base, prog, description))
