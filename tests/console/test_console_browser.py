"""The whole operator loop in a real browser: headless Chromium (Debian's) driven by Playwright.

Skipped when Playwright or /usr/bin/chromium is missing, unless HAMMR_REQUIRE_BROWSER=1 (CI
sets it after installing chromium), then they fail instead.
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hammr.console import AccessGuard, Console
from hammr.console.app import build_app

CHROMIUM = Path("/usr/bin/chromium")
REQUIRED = os.environ.get("HAMMR_REQUIRE_BROWSER") == "1"
EPISODE_MS = 240_000
"""How long a test waits for an episode to end at most (a generous bound, not a timing test)."""

try:
    from playwright.sync_api import Page, sync_playwright
except ImportError:  # pragma: no cover - depends on the environment
    if REQUIRED:
        raise
    pytest.skip("playwright is not installed", allow_module_level=True)
if not CHROMIUM.exists():
    if REQUIRED:
        raise RuntimeError("HAMMR_REQUIRE_BROWSER=1 but /usr/bin/chromium is missing")
    pytest.skip("Debian's chromium is not installed", allow_module_level=True)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def server(console: Console) -> Iterator[tuple[str, AccessGuard]]:
    import uvicorn

    port = _free_port()
    guard = AccessGuard("127.0.0.1", port)
    config = uvicorn.Config(
        build_app(console, guard), host="127.0.0.1", port=port, log_level="warning"
    )
    served = uvicorn.Server(config)
    thread = threading.Thread(target=served.run, daemon=True)
    thread.start()
    while not served.started:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}", guard
    served.should_exit = True
    thread.join(10)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with sync_playwright() as p:
        launched = p.chromium.launch(executable_path=str(CHROMIUM), headless=True)
        yield launched
        launched.close()


@pytest.fixture
def page(browser: Any, server: tuple[str, AccessGuard]) -> Iterator[Page]:
    base, guard = server
    opened = browser.new_page(viewport={"width": 1280, "height": 1100})
    opened.goto(guard.url("127.0.0.1", int(base.rsplit(":", 1)[1])))
    yield opened
    opened.close()


def _events(console: Console) -> list[dict[str, Any]]:
    with console.audit.path.open() as f:
        return [json.loads(line) for line in f]


def _reset_scene(page: Page) -> None:
    count = int(page.get_attribute("#scene-btn", "data-loaded") or 0)
    page.click("#scene-btn")
    page.wait_for_selector(f"#scene-btn[data-loaded='{count + 1}']")


def _plan(page: Page, command: str) -> str:
    page.fill("#command", command)
    page.click("#plan-btn")
    page.wait_for_selector("#plan:not([hidden])")
    page.wait_for_selector("#grounded:not([hidden])", timeout=60_000)
    return str(page.get_attribute("#plan-digest", "title"))


def test_no_token_no_access(browser: Any, server: tuple[str, AccessGuard]) -> None:
    base, _ = server
    opened = browser.new_page()
    answer = opened.goto(base + "/")
    assert answer is not None and answer.status == 403
    assert "No access" in opened.content()
    assert "hammr console" not in opened.content()
    opened.close()


def test_plan_edit_approve_and_watch_to_success(page: Page, console: Console) -> None:
    first = _plan(page, "pick up the red cube")
    assert page.locator("#plan-steps li").count() >= 4
    assert "risk" in page.inner_text("#plan-risk")
    assert page.locator("#plan-params tbody tr").count() >= 1
    assert "red cube" in page.inner_text("#grounded-objects")
    page.fill("#edit", "increase grasp offset to 2 cm")
    page.click("#edit-btn")
    page.wait_for_selector("#plan-version:text('v2')")
    second = str(page.get_attribute("#plan-digest", "title"))
    assert second != first and "grasp_offset" in page.inner_text("#plan-history")
    page.wait_for_function(
        "document.getElementById('grounded-digest').textContent.length > 0 && "
        "!document.getElementById('grounded').hidden"
    )
    page.screenshot(path=os.environ.get("HAMMR_CONSOLE_SHOT", "/tmp/hammr-console-plan.png"))
    # The robot at real time for this episode: unpaced, the episode can end before the live
    # view has shown the frames waited for below.
    console.live.pace = 1.0
    try:
        page.click("#approve-btn")
        page.wait_for_selector("#episode:text('running')", timeout=30_000)
        seq = int(page.get_attribute("#live", "data-seq") or 0)
        page.wait_for_function(
            f"Number(document.getElementById('live').dataset.seq) > {seq + 2}", timeout=60_000
        )
        page.wait_for_selector("#result:not([hidden])", timeout=EPISODE_MS)
    finally:
        console.live.pace = None
    assert page.get_attribute("#result-text", "data-verdict") == "success"
    page.wait_for_selector("#audit li:text('execution_finished')")
    assert "verified" in page.inner_text("#audit-status")
    decisions = [e["data"] for e in _events(console) if e["event"] == "decision"]
    assert {"digest": second, "approver": "alice", "kind": "approve"}.items() <= decisions[
        -1
    ].items()


def test_plan_and_reject_moves_nothing(page: Page, console: Console) -> None:
    _reset_scene(page)
    before = console.operator.state().tool_position
    executions = len([e for e in _events(console) if e["event"] == "execute"])
    digest = _plan(page, "pick up the red cube")
    page.fill("#reason", "wrong cube")
    page.click("#reject-btn")
    page.wait_for_selector("#plan-status:text('rejected')")
    assert page.is_disabled("#approve-btn")
    assert list(console.operator.state().tool_position) == list(before)
    assert len([e for e in _events(console) if e["event"] == "execute"]) == executions
    last = [e["data"] for e in _events(console) if e["event"] == "decision"][-1]
    assert last["digest"] == digest and last["kind"] == "reject" and last["reason"] == "wrong cube"


def test_stop_halts_the_arm_mid_episode(page: Page, console: Console) -> None:
    _reset_scene(page)
    _plan(page, "pick up the red cube")
    # The robot at real time for this episode: unpaced, a step can be over before the page's
    # live state shows it, and the wait below would miss step 2 altogether.
    console.live.pace = 1.0
    try:
        page.click("#approve-btn")
        page.wait_for_selector("#episode:text('step 2')", timeout=60_000)
        page.click("#stop")
        page.wait_for_selector("#result:not([hidden])", timeout=EPISODE_MS)
    finally:
        console.live.pace = None
    assert page.get_attribute("#result-text", "data-verdict") == "stopped"
    assert page.inner_text("#plan-status") == "stopped"  # not "executed"
    page.wait_for_selector("#audit li:text('execution_halted')")
    events = _events(console)
    started = max(i for i, e in enumerate(events) if e["event"] == "execution_started")
    after = events[started:]
    assert any(e["event"] == "stop" and e["data"]["who"] == "alice" for e in after)
    halted = [e["data"] for e in after if e["event"] == "execution_halted"][-1]
    assert halted["cause"] == "interrupted"
    actions = [e["data"] for e in after if e["event"] == "action"]
    cut = actions[-1]
    assert not cut["success"] and "stopped" in cut["detail"]
    assert cut["index"] == len(actions) <= 3  # no step after the stop ran
    # The stopped move's robot time is counted, in the step and in the page's result.
    assert cut["sim_time"] > 0
    robot_s = round(sum(a["sim_time"] for a in actions), 3)
    assert halted["sim_time"] == pytest.approx(robot_s, abs=1e-3)
    shown_s = re.search(r"([\d.]+) s of robot time", page.inner_text("#result-text"))
    assert shown_s is not None and float(shown_s.group(1)) == pytest.approx(robot_s, abs=2e-3)
    # The halted move never reached its goal, the tool goal shown for that step.
    shown = page.inner_text(f"#grounded-steps li:nth-child({cut['index']})")
    goal = [float(x) for x in re.findall(r"-?\d+\.\d+", shown.split("tool to")[1])[:3]]
    tool = console.operator.state().tool_position
    assert math.dist(tool, goal) > 0.005


def test_a_stack_plan_shows_the_measured_stack_top(page: Page, console: Console) -> None:
    _plan(page, "stack 2 red blocks")
    steps = page.inner_text("#grounded-steps")
    assert steps.count("onto the stack top") == 4  # two carries and two placings
    # the second block goes onto the first, named and measured
    assert "(target plane#1, as measured)" in steps
    assert re.search(r"\(target plane#1 \+ red cube#\d, as measured\)", steps)


def test_the_grounded_view_shows_each_yaw(page: Page, console: Console) -> None:
    # The approver sees which way each cube is turned and how the tool will turn to take it.
    with page.expect_response(lambda r: r.url.endswith("/api/ground")) as answer:
        _plan(page, "stack 2 red blocks")
    grounded = answer.value.json()

    def deg(rad: float | None) -> str:
        return "round" if rad is None else f"{round(math.degrees(rad))} deg"

    header = page.inner_text("#grounded-objects thead")
    assert "yaw" in header
    rows = page.locator("#grounded-objects tbody tr")
    assert rows.count() == len(grounded["objects"]) == 3
    for i, obj in enumerate(grounded["objects"]):
        cells = rows.nth(i).locator("td")
        assert cells.nth(0).inner_text() == obj["key"]
        assert cells.nth(2).inner_text() == deg(obj["yaw"])
    steps = page.locator("#grounded-steps li")
    moving = [s for s in grounded["steps"] if s["gripper"] is None]
    assert moving and all(s["yaw"] is not None for s in moving)
    for s in grounded["steps"]:
        shown = steps.nth(s["index"] - 1).inner_text()
        if s["gripper"] is None:
            assert f"tool yaw {deg(s['yaw'])}" in shown
        else:
            assert "yaw" not in shown
