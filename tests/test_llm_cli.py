"""``hammr plan --llm`` against the loopback OpenAI-compatible stub (no network)."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest
from llm_stub import Reply, StubServer

from hammr.cli import main

REPLY = {
    "category": "pick_and_lift",
    "color": "red",
    "count": 1,
    "objects": ["red cube"],
    "destination": "lift target",
}
COMMAND = "could you hoist the scarlet thingamajig for me"


@pytest.fixture
def stub(monkeypatch: pytest.MonkeyPatch) -> Iterator[StubServer]:
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    server = StubServer().start()
    yield server
    server.stop()


def test_plan_with_a_model_reads_what_the_rules_cannot(stub: StubServer, capsys) -> None:
    assert main(["plan", COMMAND]) == 2  # the rules alone refuse it
    stub.queue(Reply.content(json.dumps(REPLY)))
    argv = ["plan", COMMAND, "--llm", "openai/stub-model", "--llm-api-base", stub.api_base]
    assert main([*argv, "--llm-timeout", "2"]) == 0
    out = capsys.readouterr().out
    assert "pick_and_lift" in out and "llm:openai/stub-model" in out
    assert "AWAITING APPROVAL" in out
    assert len(stub.requests) == 1


def test_a_dead_server_is_a_clear_refusal(stub: StubServer, capsys) -> None:
    stub.queue(Reply.error(401, "bad key"))
    argv = ["plan", COMMAND, "--llm", "openai/stub-model", "--llm-api-base", stub.api_base]
    assert main(argv) == 2
    assert "key" in capsys.readouterr().err.lower()
