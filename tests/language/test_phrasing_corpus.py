"""Phrasings in the style of other benchmarks' authors: handled right, or refused, never half-done.

The corpus is :mod:`phrasings`. Every handled phrasing must come out as its task, objects,
destination and count; every refused one must raise :class:`~hammr.errors.PlanningError` (a
refusal, or "not understood" when no language model is configured), so that no phrasing of a
task hammr cannot do becomes a plan.
"""

from __future__ import annotations

import pytest
from phrasings import HANDLED, REFUSED

from hammr.errors import PlanningError
from hammr.language import CommandNotUnderstood, parse_command
from hammr.plan import Category
from hammr.planner import Planner


def test_the_corpus_is_broad() -> None:
    assert len(HANDLED) >= 130 and len(REFUSED) >= 180
    assert {c for _, c, _, _, _ in HANDLED} == set(Category)
    assert len({c for c, *_ in HANDLED}) == len(HANDLED)
    assert len(set(REFUSED)) == len(REFUSED)


@pytest.mark.parametrize(("command", "category", "objects", "destination", "count"), HANDLED)
def test_handled(
    command: str,
    category: Category,
    objects: tuple[str, ...],
    destination: str | None,
    count: int,
) -> None:
    spec = parse_command(command)
    assert (spec.category, spec.objects, spec.destination, spec.count) == (
        category,
        objects,
        destination,
        count,
    )


@pytest.mark.parametrize("command", REFUSED)
def test_refused(command: str) -> None:
    with pytest.raises(PlanningError):
        Planner().plan(command)


def test_a_refusal_quotes_the_part_hammr_cannot_do() -> None:
    with pytest.raises(PlanningError, match="'rotate it to the left'") as info:
        parse_command("take the red block and rotate it to the left")
    assert not isinstance(info.value, CommandNotUnderstood)  # never sent to a model
    with pytest.raises(PlanningError, match="tools") as info:
        parse_command("pick up the stick and use it to push the cube onto the black target")
    assert not isinstance(info.value, CommandNotUnderstood)
    with pytest.raises(PlanningError, match="gold is not a colour hammr knows"):
        parse_command("pick up the gold block")
