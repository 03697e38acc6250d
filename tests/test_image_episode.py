"""The ARM image in the loop: `run_episode(controller="image")` and `quadsim run --controller image` give
the summary of `--controller firmware`; `quadsim serve --image` answers `quadsim client` over a pty and
over TCP with the emulated image, whose PWM drives the simulated servos; bad images are one line."""
from __future__ import annotations

import json
import math
import select
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from quadsim.sim.episode import run_episode, summarize_episode
from quadsim.firmware.image import default_image
from quadsim.link.client import Client

from .conftest import ROOT

pytestmark = pytest.mark.slow  # episodes with the ARM image in the loop

STARTUP_LIMIT_S = 60.0


@pytest.fixture(scope="module")
def elf():
    return default_image()


def assert_same_summary(a: dict, b: dict) -> None:
    # The image and the host build compute the same bits (the core's own sin, atan2, exp and log), so
    # the same commands reach the physics and the summaries are equal, floats included.
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k


# The thesis turn (90 deg, the default amount) and the recommended variant over one sweep (45 deg, so the
# test stays short; the 90 deg sweep_hold turn agrees as closely, at 2390 ticks).
@pytest.mark.parametrize("variant, amount", [("thesis", None), pytest.param("sweep_hold", 45.0, marks=pytest.mark.slow)])
def test_image_episode_summary_is_the_firmware_one(elf, variant, amount):
    runs = {c: summarize_episode(run_episode(gait="turn", variant=variant, amount=amount, controller=c))
            for c in ("firmware", "image")}
    assert runs["image"]["ticks"] > 250
    assert_same_summary(runs["image"], runs["firmware"])


def test_run_cli_controller_image_prints_the_firmware_summary(elf):
    def run(controller):
        r = subprocess.run([sys.executable, "-m", "quadsim", "run", "--controller", controller], cwd=ROOT,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return r.stdout.replace(f"controller {controller}", "controller X")

    assert run("image") == run("firmware")


# ---- quadsim serve --image ----------------------------------------------------------------------------------
def start_serve(tmp_path, *where, image):
    status = tmp_path / "status.json"
    proc = subprocess.Popen([sys.executable, "-m", "quadsim", "serve", *where, "--image", str(image), "--no-realtime",
                             "--status-file", str(status)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    ready, _, _ = select.select([proc.stdout], [], [], STARTUP_LIMIT_S)
    url = proc.stdout.readline().strip() if ready else ""
    if not url:
        proc.kill()
        pytest.fail(f"quadsim serve --image printed no port: {proc.stderr.read()}")
    return proc, url, status


def stop_serve(proc) -> str:
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=STARTUP_LIMIT_S)
    assert proc.returncode == 0, err
    return out


def status_after(path, predicate):
    deadline = time.monotonic() + STARTUP_LIMIT_S
    while time.monotonic() < deadline:
        try:
            s = json.loads(path.read_text())
        except (FileNotFoundError, ValueError):
            s = None
        if s and predicate(s):
            return s
        time.sleep(0.01)
    pytest.fail("the server's status never got there")


@pytest.mark.parametrize("where", [("--pty",), ("--tcp", "0")])
def test_serve_image_answers_the_client_and_its_pwm_drives_the_servos(tmp_path, elf, where):
    proc, url, status = start_serve(tmp_path, *where, image=elf)
    try:
        with Client(url, timeout_s=5.0) as c:
            s0 = status_after(status, lambda s: s["tick"] > 2)
            spawn = np.array(s0["servo_command_rad"])
            assert np.allclose(c.get_joints(), 0.0)  # the image boots with its servos centred, unarmed
            s1 = status_after(status, lambda s: s["tick"] > s0["tick"] + 5)
            assert np.array_equal(s1["servo_command_rad"], spawn)  # no pulses yet: held where it spawned
            c.set_joints(spawn)  # arms the outputs at the spawn stance
            c.turn(math.radians(45))
            tick = status_after(status, lambda s: True)["tick"]
            s2 = status_after(status, lambda s: s["tick"] > tick + 10 and s["idle"])
    finally:
        out = stop_serve(proc)
    assert 20.0 < math.degrees(s2["base_yaw_rad"] - s0["base_yaw_rad"]) < 60.0  # commanded 45 deg
    assert out.startswith("served ")


@pytest.mark.parametrize("image, problem", [("missing.elf", "does not exist"), ("host.o", "not a 32-bit"),
                                            ("arm.o", "no loadable segment"), ("arm.elf", "not a quadsim board image")])
def test_serve_bad_image_is_one_line(tmp_path, image, problem):
    (tmp_path / "f.c").write_text("int f(void) { return 1; }\nvoid g(void) { for (;;) {} }\n")
    subprocess.run(["cc", "-c", str(tmp_path / "f.c"), "-o", str(tmp_path / "host.o")], check=True)
    arm = ["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-g", str(tmp_path / "f.c")]
    subprocess.run([*arm, "-c", "-o", str(tmp_path / "arm.o")], check=True)
    # A linked ARM image whose vector table points at g(): it runs, but it is not this firmware.
    (tmp_path / "v.c").write_text("void g(void);\n__attribute__((section(\".isr_vector\"), used)) "
                                  "static void *const vt[2] = {(void *)0x20001000, (void *)g};\n")
    subprocess.run([*arm[:-1], str(tmp_path / "f.c"), str(tmp_path / "v.c"), "-nostdlib", "-nostartfiles",
                    "-Wl,-Ttext=0x08000000", "-Wl,--section-start=.isr_vector=0x08000000", "-Wl,-Ttext=0x08000400",
                    "-o", str(tmp_path / "arm.elf")], check=True)
    r = subprocess.run([sys.executable, "-m", "quadsim", "serve", "--pty", "--image", str(tmp_path / image),
                        "--no-realtime"], cwd=ROOT, capture_output=True, text=True, timeout=STARTUP_LIMIT_S)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and problem in r.stderr, r.stderr
    assert r.stdout == ""


def test_a_faulting_image_is_one_message_with_its_function_and_registers(elf):
    from quadsim.link.server import PtyLink, Server
    from stm32emu import EmulationError

    server = Server(PtyLink(), image=elf)
    try:
        m = server.fw.b.m
        m.patch(m.image.address("app_control_tick"), b"\xfe\xde")  # udf #254: an undefined instruction
        with pytest.raises(EmulationError) as exc:
            server.serve(lambda: False, realtime=False)
    finally:
        server.close()
    text = str(exc.value)
    assert "undefined instruction" in text and "app_control_tick()" in text and "pc=" in text and "\n" not in text


def test_image_pwm_commands_are_the_pulses_and_stay_near_the_float_commands(elf):
    # The servos commanded from the 1 us compare values (what the robot's servos get) instead of the
    # firmware's float angles: the thesis turn measured 78.98 deg against 78.75 deg, 5.06 mm against 5.32.
    pwm = summarize_episode(run_episode(gait="turn", controller="image_pwm"))
    fw = summarize_episode(run_episode(gait="turn", controller="firmware"))
    assert pwm["achieved"] != fw["achieved"]  # the quantisation does reach the physics
    assert pwm["achieved"] == pytest.approx(fw["achieved"], abs=1.0)
    assert pwm["lateral_drift_mm"] == pytest.approx(fw["lateral_drift_mm"], abs=1.0)
    assert pwm["fell"] == fw["fell"]


@pytest.mark.parametrize("variant", ["thesis", "sweep_hold"])
def test_variant_images_get_the_walk_header_regen_writes(variant):
    from quadsim.firmware.codegen import render_walk_header
    from quadsim.firmware.image import walk_header_for
    from quadsim.gait.variants import resolve_params

    def body(text):  # past the DO-NOT-EDIT banner, which names the generator
        return text[text.index("#ifndef"):]

    assert body(walk_header_for(resolve_params(variant))) == body(render_walk_header(variant=variant))
