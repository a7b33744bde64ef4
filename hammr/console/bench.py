"""Benchmark of the console in a real browser (headless Debian chromium through Playwright).

Measures, on the page itself: from the Plan click to the plan's text shown; from the Plan
click to the grounded view (image with detections) shown; and, during one approved episode
at the chosen pace, frames shown per wall-clock second and simulated seconds per wall second.

    python -m hammr.console.bench --plans 5 --pace 1.0

Needs ``hammr[console]``, the ``playwright`` package and ``/usr/bin/chromium``.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import threading
import time
from pathlib import Path

from hammr.console import AccessGuard
from hammr.console.app import build_app
from hammr.console.server import build_console

_COUNT_FRAMES = """() => {
  const img = document.getElementById('live');
  window.hammrSeen = [];
  new MutationObserver(() => window.hammrSeen.push([performance.now(), Number(img.dataset.seq)]))
    .observe(img, {attributes: true, attributeFilter: ['data-seq']});
}"""


def main() -> None:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=5, help="plan + grounded repetitions")
    parser.add_argument("--pace", type=float, default=1.0, help="sim seconds per wall second")
    parser.add_argument("--fps", type=float, default=12.0, help="the live view's frame cap")
    parser.add_argument("--port", type=int, default=8791)
    parser.add_argument("--command", default="pick up the red cube")
    args = parser.parse_args()

    import uvicorn
    from playwright.sync_api import sync_playwright

    folder = Path(tempfile.mkdtemp(prefix="hammr-console-bench-"))
    console = build_console(
        folder / "audit.jsonl", operator_name="bench", pace=args.pace, fps=args.fps
    )
    guard = AccessGuard("127.0.0.1", args.port)
    server = uvicorn.Server(
        uvicorn.Config(
            build_app(console, guard), host="127.0.0.1", port=args.port, log_level="warning"
        )
    )
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.05)
    plan_ms: list[float] = []
    ground_ms: list[float] = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True)
            page = browser.new_page(viewport={"width": 1280, "height": 1100})
            page.goto(guard.url("127.0.0.1", args.port))
            for _ in range(args.plans):
                page.evaluate("document.getElementById('plan').hidden = true")
                page.evaluate("document.getElementById('grounded').hidden = true")
                page.fill("#command", args.command)
                start = time.perf_counter()
                page.click("#plan-btn")
                page.wait_for_selector("#plan:not([hidden])")
                plan_ms.append((time.perf_counter() - start) * 1000)
                page.wait_for_selector("#grounded:not([hidden])", timeout=120_000)
                ground_ms.append((time.perf_counter() - start) * 1000)
            page.evaluate(_COUNT_FRAMES)
            page.click("#approve-btn")
            page.wait_for_selector("#result:not([hidden])", timeout=600_000)
            seen = page.evaluate("window.hammrSeen")
            verdict = page.get_attribute("#result-text", "data-verdict")
            browser.close()
    finally:
        server.should_exit = True
        console.close()
    print(f"plan text shown: median {statistics.median(plan_ms):.0f} ms, max {max(plan_ms):.0f} ms")
    print(
        f"grounded view shown: median {statistics.median(ground_ms):.0f} ms, "
        f"max {max(ground_ms):.0f} ms"
    )
    if len(seen) >= 2:
        wall = (seen[-1][0] - seen[0][0]) / 1000
        shown = len(seen) - 1
        episode = console.episode().get("result") or {}
        print(
            f"live view: {shown / wall:.1f} frames/s shown over {wall:.1f} s of wall time; "
            f"episode {verdict}, {episode.get('sim_time')} s of robot time "
            f"({float(episode.get('sim_time') or 0) / wall:.2f} sim s per wall s, pace {args.pace})"
        )


if __name__ == "__main__":
    main()
