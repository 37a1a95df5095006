"""The filter table: every name builds its core, and --filter lists parse or are refused with the choices."""

from __future__ import annotations

import pytest

from vtvl_nav.config import NavConfig
from vtvl_nav.registry import FILTERS, make_core, parse_filters


def test_every_filter_builds_a_core_of_its_name():
    for name in FILTERS:
        core = make_core(name, NavConfig())
        assert core.name == name
        for meth in ("initialize", "predict", "update_baro", "update_range", "update_position", "update_velocity"):
            assert callable(getattr(core, meth))


def test_filter_lists():
    assert parse_filters("all") == list(FILTERS) == ["riekf", "ekf", "inekf", "ukf"]
    assert parse_filters("both") == ["riekf", "ekf"]
    assert parse_filters("inekf, ukf") == ["inekf", "ukf"]
    assert parse_filters("vtvl_nav.riekf:RIEKF") == ["vtvl_nav.riekf:RIEKF"]
    for bad in ("kalman9000", "riekf,nope", "", "riekf,riekf"):
        with pytest.raises(ValueError, match="filter"):
            parse_filters(bad)
