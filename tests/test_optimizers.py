"""The registry of optimisers: --optimizer chooses among the registered ones, and only those."""

from __future__ import annotations

import pytest

from excit_cli.errors import UnknownChoiceError
from excit_cli.excitation import search, tlbo
from excit_cli.excitation.search import OPTIMIZERS, register, search_settings


def test_an_unknown_optimizer_lists_every_registered_one(monkeypatch):
    """An optimiser registered as 'teaching' is among the choices, and the closest one."""
    monkeypatch.setitem(OPTIMIZERS, "teaching", tlbo.OPTIMIZER)
    with pytest.raises(UnknownChoiceError) as caught:
        search_settings("teachin", None, None, None)
    assert caught.value.choices == ["cma-es", "teaching", "tlbo"]
    assert str(caught.value) == (
        "unknown optimizer 'teachin' (did you mean 'teaching'?); valid: cma-es, teaching, tlbo"
    )


def test_a_name_is_registered_once(monkeypatch):
    """Registering a second optimiser under 'tlbo' is refused; the first one stays."""
    monkeypatch.setattr(search, "OPTIMIZERS", dict(OPTIMIZERS))
    with pytest.raises(ValueError, match="'tlbo' is already registered"):
        register(tlbo.OPTIMIZER)
    assert search.OPTIMIZERS["tlbo"] is tlbo.OPTIMIZER
