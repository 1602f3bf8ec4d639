"""The README's picture of `play.py --viewer web`, taken from a real run on the CPU:

    python tools/web_viewer_screenshot.py [--out docs/images/web_viewer.png] [--steps 100]

Plays the repository's pretrained go2_multiview (RD off, so both depth images show) on a gap course at
difficulty 0.5, serves it as play.py does, lets it run --steps control steps, pauses it from the page and
has Debian's headless Chromium, driven by Playwright, take the page (software WebGL; its notice hidden).
"""

import argparse
import os
import re
import sys
import threading

import warp as wp

from legged_gym import LEGGED_GYM_ROOT_DIR
from legged_gym.scripts import play
from legged_gym.utils import checkpoints, cli
from legged_gym.utils.outputs import check_file
from legged_gym.viewer.driver import WebViewer

STATUS = re.compile(r"^step \d+")
# The repository's run and picture, from whatever working folder the tool is run.
RUN = os.path.join(LEGGED_GYM_ROOT_DIR, "pretrained", "go2_multiview")
OUT = os.path.join(LEGGED_GYM_ROOT_DIR, "docs", "images", "web_viewer.png")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=OUT)
    p.add_argument("--steps", type=cli._positive_int, default=100, help="control steps before the picture")
    p.add_argument("--port", type=cli._port, default=8080)
    args = p.parse_args(argv)
    play_args = play.play_parser().parse_args(
        ["--task", "go2_multiview", "--load_run", RUN, "--device", "cpu", "--num_envs", "1",
         "--terrain", "gap", "--difficulty", "0.5", "--rd", "off"])
    wp.config.log_level = wp.LOG_WARNING
    try:  # a bad --out or a missing run is one line, as in play.py, before the env is built
        check_file(args.out, "--out")
        cfgs = play.play_cfgs(play_args)
        from playwright.sync_api import sync_playwright

        env, _, policy, _ = play.make_env_and_policy(play_args, cfgs)
    except (checkpoints.CheckpointError, KeyError, ValueError) as err:
        sys.exit(f"error: {cli.error_line(err)}")
    viewer, stop = WebViewer(env, policy, args.port), threading.Event()
    loop = threading.Thread(target=viewer.run, args=(stop,))
    loop.start()
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium",
                                         args=["--enable-unsafe-swiftshader", "--use-angle=swiftshader"])
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            page.set_default_timeout(120_000)
            page.goto(viewer.url)
            status = page.locator("p", has_text=STATUS)
            status.wait_for()
            page.wait_for_function(f"() => /step (\\d+)/.exec(document.body.innerText)?.[1] >= {args.steps}")
            page.get_by_role("button", name="Pause", exact=True).click()
            status.filter(has_text="(paused)").wait_for()
            page.add_style_tag(content=".mantine-Notifications-root { display: none !important; }")
            page.wait_for_timeout(1000)  # a frame or two of the paused scene
            os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
            page.screenshot(path=args.out)
            browser.close()
    finally:
        stop.set()
        loop.join()
        viewer.close()
    print(f"wrote {args.out} ({os.path.getsize(args.out) // 1024} KB) at step {viewer.steps}")


if __name__ == "__main__":
    main()
