"""The registry of optimisers: --optimizer chooses among the registered ones, and only those."""

from __future__ import annotations

import pytest

from excit_cli.errors import UnknownChoiceError
from excit_cli.excitation import search, tlbo
from excit_cli.excitation.search import register, search_settings


class _Teaching(type(tlbo.OPTIMIZER)):
    """TLBO registered under a second name."""

    name = "teaching"


def test_an_unknown_optimizer_lists_every_registered_one(monkeypatch):
    """A registry of 'tlbo' and 'teaching': a misspelt name is shown both, the closest first."""
    monkeypatch.setattr(search, "OPTIMIZERS", {"tlbo": tlbo.OPTIMIZER})
    register(_Teaching())
    with pytest.raises(UnknownChoiceError) as caught:
        search_settings("teachin", None, None, None)
    assert str(caught.value) == (
        "unknown optimizer 'teachin' (did you mean 'teaching'?); valid: teaching, tlbo"
    )


def test_a_name_is_registered_once(monkeypatch):
    """Registering a second optimiser under 'tlbo' is refused; the first one stays."""
    monkeypatch.setattr(search, "OPTIMIZERS", {"tlbo": tlbo.OPTIMIZER})
    with pytest.raises(ValueError, match="'tlbo' is already registered"):
        register(type(tlbo.OPTIMIZER)())
    assert search.OPTIMIZERS["tlbo"] is tlbo.OPTIMIZER
