"""The control panel in a real browser: headless Chromium (Debian's, driven by playwright) on ``quadsim panel``
against a real ``quadsim serve --tcp`` subprocess (the C firmware answering), one browser page for the module.

The tests run in file order on the shared page; the lost-link test stops the server, so it comes last but one.
"""
from __future__ import annotations

import math
import os
import select
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("viser", reason="the panel needs the [panel] extra")
pytest.importorskip("playwright", reason="the browser tests need playwright (the [test] extra)")

from playwright.sync_api import expect  # noqa: E402

from quadsim.panel.app import Panel  # noqa: E402
from quadsim.panel.screenshot import (SETTLE_MS, browser, chromium_path, dismiss_notices, open_page,  # noqa: E402
                                      show_tab, structure_similarity)

from .conftest import ROOT, run_cli  # noqa: E402

pytestmark = pytest.mark.slow  # a browser against a served robot

STARTUP_LIMIT_S = 60.0
WAIT_MS = 10_000  # what a panel action may take to show in the page (a reply is ms; the page is slower)
GOLDEN = ROOT / "docs" / "panel.png"
EPISODE = "docs/panel_episode.npz"
GOLDEN_TICK = 100


def _start_serve(port: int = 0):
    proc = subprocess.Popen([sys.executable, "-m", "quadsim", "serve", "--tcp", str(port)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONHASHSEED="0"))
    ready, _, _ = select.select([proc.stdout], [], [], STARTUP_LIMIT_S)
    url = proc.stdout.readline().strip() if ready else ""
    if not url:
        proc.kill()
        pytest.fail(f"quadsim serve did not start: {proc.stderr.read()}")
    return proc, url


def _stop_serve(proc) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=STARTUP_LIMIT_S)


@pytest.fixture(scope="module")
def serve():
    from quadsim.common.errors import InputError

    try:
        chromium_path()
    except InputError as exc:
        pytest.fail(f"{exc} (`make test` installs Debian's chromium)")
    state = {}
    state["proc"], state["url"] = _start_serve()
    yield state
    _stop_serve(state["proc"])


@pytest.fixture(scope="module")
def panel(serve):
    p = Panel(port=serve["url"], http_port=0)
    p.start()
    yield p
    p.stop()


@pytest.fixture(scope="module")
def page(panel):
    requests = []
    with browser() as ctx:
        pg = open_page(ctx, panel.url, on_request=lambda r: requests.append(r.url))
        pg.requests = requests
        pg.set_default_timeout(WAIT_MS)
        dismiss_notices(pg)
        yield pg


@pytest.fixture(autouse=True)
def connected(request):
    """Each test but the link tests starts connected, so one test's lost link does not fail the next."""
    if "panel" in request.fixturenames and "link" not in request.node.name:
        panel, serve = request.getfixturevalue("panel"), request.getfixturevalue("serve")
        if not panel.link.connected:
            panel.connect(serve["url"])


def control(page, label: str):
    """The GUI element labelled ``label`` (viser ties each label to its control's id)."""
    uid = page.locator(f"xpath=//label[normalize-space(.)='{label}']").first.get_attribute("for")
    return page.locator(f'[id="{uid}"]')


def text_box(page, label: str):
    """The text box labelled ``label`` (a text input carries no id of its own: it is the label's row)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::p/parent::div"
                        "/following-sibling::div[1]//input").first


def slider_box(page, label: str):
    """The number box beside the slider ``label``."""
    return control(page, label).locator("xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]").locator(
        "input:not([type=hidden])")


def vector_inputs(page, label: str):
    """The three number boxes of the table row ``label``."""
    return control(page, label).locator("xpath=ancestor::div[count(.//input)=3][1]").locator("input")


def type_into(box, text: str) -> None:
    """Type ``text`` into ``box`` as a person does: select what is there, type over it, leave the box."""
    box.click()
    box.press("Control+a")
    box.press_sequentially(text)
    box.press("Tab")


def set_row(page, label: str, values) -> None:
    for box, v in zip(vector_inputs(page, label).all(), values):
        type_into(box, f"{v:g}")


def select_mode(page, panel, option: str) -> None:
    """Switch the table to ``option``; the panel fills it from the robot (a Recv) before anything is typed."""
    if panel.table_kind.value == option:
        return
    control(page, "Mode").click()
    page.get_by_role("option", name=option).click()
    says(page, panel, f"Received {option.split()[0].lower()}.")


def click(page, name: str) -> None:
    page.get_by_role("button", name=name, exact=True).click()


def says(page, panel, text: str) -> None:
    """The page shows ``text`` (within WAIT_MS); a failure names the panel's last message."""
    try:
        expect(page.get_by_text(text).first).to_be_visible(timeout=WAIT_MS)
    except AssertionError:
        raise AssertionError(f"the page never showed {text!r}; the panel's message: {panel.message.content!r}, "
                             f"its link status: {panel.status.content!r}") from None


def wait_until(predicate, timeout_s: float = WAIT_MS / 1000):
    end = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if (value is not None and value is not False) or time.monotonic() > end:
            return value
        time.sleep(0.05)


def _drag_slider(page, label: str, fraction: float) -> float:
    """Drag the slider ``label``'s thumb to ``fraction`` of its track (beyond 1: past the end); returns
    the value the slider shows after the release."""
    root = control(page, label)
    root.scroll_into_view_if_needed()
    track = root.locator(".mantine-Slider-track").bounding_box()
    thumb = root.locator("[role=slider]")
    tb = thumb.bounding_box()
    page.mouse.move(tb["x"] + tb["width"] / 2, tb["y"] + tb["height"] / 2)
    page.mouse.down()
    y = track["y"] + track["height"] / 2
    for f in np.linspace(0.0, 1.0, 6)[1:]:
        page.mouse.move(tb["x"] + (track["x"] + fraction * track["width"] - tb["x"]) * f, y)
    page.mouse.up()
    return float(thumb.get_attribute("aria-valuenow"))


def test_a_slider_move_reaches_the_robot_as_set_joints(page, panel):
    show_tab(page, "Robot")
    before = panel.link.get("joints")
    shown_deg = _drag_slider(page, "RF femur", 0.7)
    assert abs(shown_deg - math.degrees(before[0, 1])) > 5.0, "the drag did not move the slider"
    got = wait_until(lambda: (lambda q: q if abs(math.degrees(q[0, 1]) - shown_deg) < 1e-3 else None)(
        panel.link.get("joints")))
    assert got is not None, f"get joints never showed RF femur at {shown_deg} deg"
    # One slider moved one joint: the other eleven are what they were.
    others = np.ones((4, 3), dtype=bool)
    others[0, 1] = False
    np.testing.assert_allclose(got[others], before[others], atol=1e-6)
    says(page, panel, "Sent set joints from the sliders")


def test_a_slider_stops_at_the_servo_limit_and_a_typed_value_beyond_it_is_refused(page, panel):
    hi_deg = float(panel.hi_deg[1, 2])
    assert _drag_slider(page, "RB tibia", 1.5) == hi_deg  # dragged past the end: it stops at the limit
    assert wait_until(lambda: abs(math.degrees(panel.link.get("joints")[1, 2]) - hi_deg) < 1e-3)
    before = panel.link.get("joints")
    box = slider_box(page, "LF coxa")
    box.fill("120")  # at once, as pasted: typed key by key, "1" and "12" are moves of their own
    box.press("Tab")
    says(page, panel, "LF coxa: 120 deg is outside the servo limits [-90, 90] deg")
    time.sleep(3 * 0.3)  # past the slider's settle time: a send would have happened by now
    np.testing.assert_array_equal(panel.link.get("joints"), before)
    # The table refuses a typed value beyond the limits before sending too.
    select_mode(page, panel, "Joints (deg)")
    set_row(page, "LB", (0.0, 95.0, 0.0))
    click(page, "Send")
    says(page, panel, "LB femur: 95 deg is outside the servo limits [-90, 90] deg; nothing sent")
    np.testing.assert_array_equal(panel.link.get("joints"), before)


def test_the_offsets_table_round_trips(page, panel):
    select_mode(page, panel, "Offsets (deg)")
    sent = (1.5, -2.0, 0.25)
    set_row(page, "RB", sent)
    click(page, "Send")
    says(page, panel, "Sent set offsets; the robot accepted it.")
    np.testing.assert_allclose(np.degrees(panel.link.get("offsets")[1]), sent, atol=1e-5)
    set_row(page, "RB", (0.0, 0.0, 0.0))
    click(page, "Recv")
    boxes = vector_inputs(page, "RB")
    for k, v in enumerate(sent):
        expect(boxes.nth(k)).to_have_value(f"{v:g}", timeout=WAIT_MS)
    set_row(page, "RB", (0.0, 0.0, 0.0))
    click(page, "Send")
    assert wait_until(lambda: not np.any(panel.link.get("offsets")))


def test_a_refused_command_shows_what_was_refused_and_why(page, panel):
    panel.link.set("joints", panel.q_home_rad)  # the earlier tests left a joint at its limit
    select_mode(page, panel, "Positions (mm, body frame: X right, Y up, Z forward)")
    before = panel.link.get("joints")
    set_row(page, "LF", (-300.0, -45.0, 300.0))
    click(page, "Send")
    says(page, panel, "The robot refused set positions: the LF foot at (-300, -45, 300) mm is out of the "
                            "leg's reach")
    np.testing.assert_array_equal(panel.link.get("joints"), before)


def test_turn_and_stop_reach_the_robot_and_a_turn_too_large_is_not_sent(page, panel):
    show_tab(page, "Robot")
    type_into(control(page, "Turn (deg, + left)"), "1000")
    click(page, "Turn")
    says(page, panel, "turn: 1000 deg is beyond the robot's +-720 deg at once; nothing sent")
    before = panel.link.get("joints")
    type_into(control(page, "Turn (deg, + left)"), "30")
    click(page, "Turn")
    says(page, panel, "Queued turn 30 deg.")
    assert wait_until(lambda: np.abs(panel.link.get("joints") - before).max() > 0.05), "the robot never turned"
    click(page, "Stop")
    says(page, panel, "Stopped; the walk script is cleared.")


def test_the_leveling_fields_give_the_offsets_of_quadsim_level(page, panel, tmp_path):
    heights = (1.2, -0.4, 0.0, 0.85)
    cli_out = tmp_path / "cli.yaml"
    subprocess.run([sys.executable, "-m", "quadsim", "level", "--heights", *map(str, heights), "--out", str(cli_out)],
                   cwd=ROOT, check=True, capture_output=True)
    show_tab(page, "Calibrate")
    for leg, h in zip(("RF", "RB", "LF", "LB"), heights):
        type_into(control(page, f"{leg} height (mm)"), f"{h:g}")
    panel_out = tmp_path / "panel.yaml"
    type_into(text_box(page, "Robot file to write"), str(panel_out))
    click(page, "Save to the robot file")
    says(page, panel, "Wrote")
    assert str(panel_out) in panel.message.content
    assert panel_out.read_bytes() == cli_out.read_bytes()
    # The offsets shown are the ones written, and "try on the robot" sets them on the running firmware.
    from quadsim.model.robot import LEG_NAMES, load_robot

    written_deg = np.degrees([load_robot(cli_out).assembly[n].offset for n in LEG_NAMES])
    says(page, panel, ", ".join(f"{v:.3f}" for v in written_deg[0]))
    click(page, "Try on the robot")
    says(page, panel, "Sent set offsets: the robot runs the leveled offsets now")
    np.testing.assert_allclose(np.degrees(panel.link.get("offsets")), written_deg, atol=1e-5)
    panel.link.set("offsets", np.zeros((4, 3)))


GIZMO_PX = 90  # the axes gizmo in the view's lower left corner is red, green and blue too: left out
SCENE_RIGHT_PX = 860  # the GUI floats over the view's right part (from x = 880 px in a 1280 px page): left out
SCENE_BOX = (0, 0, SCENE_RIGHT_PX, 800)  # the 3D view: the GUI's text is checked as text, and its lines wrap
# The same replay scores 0.95-1.0 (1.0 on an idle machine; a loaded one draws late), the live robot
# without the replay's marks 0.88.
SCENE_MIN_SIMILARITY = 0.92


def _hue_pixels(png: bytes, hue: str) -> int:
    """Pixels of the 3D view that are clearly green or red (the colours are rendered through sRGB, so by
    dominance, not by value), outside the axes gizmo and the GUI."""
    import io

    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    a = a[:, :SCENE_RIGHT_PX].copy()
    a[-GIZMO_PX:, :GIZMO_PX] = 255
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    mask = (g > r + 60) & (g > b + 60) if hue == "green" else (r > g + 100) & (r > b + 100)
    return int(mask.sum())


def test_a_replay_of_the_committed_report_draws_its_support_polygon(page, panel):
    show_tab(page, "Replay")
    type_into(text_box(page, "Episode log or report folder"), "results/turn-thesis")
    click(page, "Open")
    says(page, panel, "A report folder holds no joint angles")
    expect(slider_box(page, "Tick")).to_have_value("0")
    type_into(slider_box(page, "Tick"), "100")
    says(page, panel, "support polygon of 3 feet, margin +41.9 mm")
    green = panel.replay.margin_colour(100)
    assert green == (40, 170, 70)
    page.wait_for_timeout(500)
    canvas = page.locator("canvas").first
    assert _hue_pixels(canvas.screenshot(), "green") > 500, "no green support polygon in the 3D view"
    # Clicking a step in the step table jumps there.
    page.get_by_role("button", name="1 RF").click()
    says(page, panel, "step 1 (RF moves)")
    assert panel.replay_tick.value == panel.replay.tick_at(panel.replay.steps[1]["start_t_s"])
    # A margin below zero turns the polygon red.
    k = int(np.nanargmin(panel.replay.margin_mm))
    type_into(slider_box(page, "Tick"), str(k))
    says(page, panel, f"tick {k},")
    page.wait_for_timeout(500)
    assert _hue_pixels(canvas.screenshot(), "green") < 50, "the polygon is still green with the CoM outside"
    assert _hue_pixels(canvas.screenshot(), "red") > 500, "the polygon is not red with the CoM outside"


def test_the_episode_replay_looks_like_the_committed_screenshot(page, panel):
    show_tab(page, "Replay")
    type_into(text_box(page, "Episode log or report folder"), EPISODE)
    click(page, "Open")
    says(page, panel, "190 ticks")
    expect(slider_box(page, "Tick")).to_have_value("0")  # the timeline is back at its start in the page too
    type_into(slider_box(page, "Tick"),
              str(GOLDEN_TICK))
    says(page, panel, f"tick {GOLDEN_TICK},")
    page.mouse.move(0, 0)  # no hover highlight
    page.wait_for_timeout(SETTLE_MS)
    shot = page.screenshot()
    score = structure_similarity(shot, GOLDEN.read_bytes(), SCENE_BOX)
    assert score >= SCENE_MIN_SIMILARITY, (
        f"the replay view differs from docs/panel.png in structure (similarity {score:.3f}); if the change is "
        f"meant, regenerate it: quadsim panel --replay {EPISODE} --tick {GOLDEN_TICK} --screenshot docs/panel.png")
    # The same view without the robot and its marks is far from it: the comparison can fail.
    click(page, "Back to the live robot")
    show_tab(page, "Robot")
    page.wait_for_timeout(1000)
    other = structure_similarity(page.screenshot(), GOLDEN.read_bytes(), SCENE_BOX)
    assert other < SCENE_MIN_SIMILARITY, f"a view without the replay scores {other:.3f}: the comparison cannot fail"


def test_the_readme_screenshot_carries_its_generator_and_passes_its_check():
    from PIL import Image

    banner = Image.open(GOLDEN).text.get("Comment", "")
    command = f"quadsim panel --replay {EPISODE} --tick {GOLDEN_TICK} --screenshot docs/panel.png"
    assert banner == f"DO NOT EDIT: generated by `{command}`"
    # A process of its own: playwright's sync API runs one browser session per thread, and this module's is open.
    r = run_cli(*command.split()[1:], "--check", "--http-port", "0", timeout=300)
    assert r.returncode == 0, r.stderr
    assert "docs/panel.png: up to date" in r.stdout


def test_a_port_that_cannot_be_opened_shows_a_message_and_sends_nothing(page, panel, serve):
    show_tab(page, "Robot")
    type_into(text_box(page, "Port"), "/dev/quadsim-no-such-port")
    page.get_by_role("button", name="Connect", exact=True).click()
    says(page, panel, "Cannot connect:")
    says(page, panel, "could not open port /dev/quadsim-no-such-port")
    says(page, panel, "Link: not connected")
    click(page, "Walk")
    says(page, panel, "Not connected: nothing sent.")
    type_into(text_box(page, "Port"), serve["url"])
    page.get_by_role("button", name="Connect", exact=True).click()
    says(page, panel, f"Link: connected to {serve['url']}")


def test_a_lost_link_shows_at_once_and_the_panel_reconnects_when_asked(page, panel, serve):
    port = int(serve["url"].rsplit(":", 1)[1])
    serve["proc"].kill()  # the robot's end goes away without a word, like a pulled cable
    serve["proc"].wait()
    t0 = time.monotonic()
    says(page, panel, "Link lost:")
    assert time.monotonic() - t0 < 3.0, "the lost link took more than 3 s to show"
    serve["proc"], serve["url"] = _start_serve(port)
    page.get_by_role("button", name="Connect", exact=True).click()
    says(page, panel, f"Link: connected to {serve['url']}")
    assert panel.link.get("joints").shape == (4, 3)


def test_the_page_fetches_nothing_from_outside_this_machine(page):
    outside = [u for u in page.requests if not u.startswith(("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:"))]
    assert page.requests, "no request was seen: the check saw nothing"
    assert not outside, f"the page fetched from outside: {outside[:5]}"
