"""The navigation filter cores by name (ROS-free): one table for the nodes, the launcher, replay and campaigns."""

from __future__ import annotations

import importlib

from .config import NavConfig
from .interface import FilterCore

__all__ = ["FILTERS", "make_core", "parse_filters"]

#: filter name -> "module:Class" of its core (a "module:Class" string is accepted as a name as well); each has a
#: node ``vtvl_nav_<name>``
FILTERS = {
    "riekf": "vtvl_nav.riekf:RIEKF",
    "ekf": "vtvl_nav.ekf:QuaternionEKF",
    "inekf": "vtvl_nav.inekf:InEKF",
    "ukf": "vtvl_nav.ukf:UKF",
}


def make_core(filter_name: str, cfg: NavConfig) -> FilterCore:
    """A fresh filter core: a name of :data:`FILTERS` or ``"package.module:Class"`` (constructed as ``Class(cfg)``)."""
    target = FILTERS.get(filter_name, filter_name)
    if ":" not in target:
        raise ValueError(f"unknown filter {filter_name!r}: choose from {sorted(FILTERS)} or give 'module:Class'")
    mod, cls = target.split(":", 1)
    return getattr(importlib.import_module(mod), cls)(cfg)


def parse_filters(spec: str) -> list[str]:
    """The ``--filter`` argument of the evaluation scripts: ``all`` (every core of :data:`FILTERS`), ``both``
    (the paper's two, ``riekf,ekf``), or a comma-separated list of names and ``module:Class`` strings."""
    s = spec.strip()
    if s == "all":
        return list(FILTERS)
    if s == "both":
        return ["riekf", "ekf"]
    names = [n.strip() for n in s.split(",") if n.strip()]
    bad = [n for n in names if n not in FILTERS and ":" not in n]
    if not names or bad:
        raise ValueError(
            f"unknown filter {', '.join(bad) or spec!r}: choose from {sorted(FILTERS)}, all, both or 'module:Class'"
        )
    if len(set(names)) != len(names):
        raise ValueError(f"filter listed twice in {spec!r}")
    return names
