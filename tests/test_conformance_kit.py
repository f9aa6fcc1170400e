"""The conformance kit catches each offence with its own message, and passes a method that
commits none (on every built-in scene it can run)."""

from pathlib import Path

import pytest

import redbench
from redbench.method.registry import load_plugin_file

OFFENDERS = load_plugin_file(Path(__file__).parent / "plugins" / "kit_offenders.py")


@pytest.fixture(scope="module")
def s1():
    return redbench.load_problem("paper-s1")


@pytest.mark.parametrize("name, message", [
    ("kit-wrong-shape", "paper-s1: step 1 (t = 0.1 s) returned shape (2,), expected (3,)"),
    ("kit-changes-q0", "changed the problem it was handed: q0"),
    ("kit-changes-criterion", "changed the problem it was handed: criterion"),
    ("kit-changes-obstacle", "changed the problem it was handed: scene geometry (robot and obstacles)"),
    ("kit-changes-limits", "changed the problem it was handed: robot joint limits"),
    ("kit-changes-defaults", "changed the problem it was handed: scene method defaults"),
    ("kit-ignores-target", "does not follow the path: tracking error"),
    ("kit-seeded-from-pid", "not deterministic: q differs between this process and a fresh one"),
])
def test_each_offence_has_its_own_message(s1, name, message):
    with pytest.raises(AssertionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        redbench.check_method(OFFENDERS[name], s1)
    assert redbench.load_problem("paper-s1").q0[0] == pytest.approx(s1.q0[0])  # the caller's problem untouched
    assert s1.criterion.lam == pytest.approx(0.045)


def test_a_step_that_never_returns_hits_the_time_limit(s1):
    with pytest.raises(AssertionError, match="exceeded the time limit of 1 s"):
        redbench.check_method(OFFENDERS["kit-never-returns"], s1, time_limit=1.0)


def test_a_method_with_no_offence_passes_on_every_scene_it_can_run():
    done = redbench.check_method_everywhere(OFFENDERS["kit-good"])
    assert set(done) == {"paper-gpm", "paper-s1", "paper-s2", "paper-s2-lambda40", "paper-timing", "window",
                         "panda-pose", "panda-shelf", "ur5-rail-window", "iiwa-pose", "iiwa-shelf"}


def test_determinism_in_process_only_when_asked(s1):
    redbench.check_method(OFFENDERS["kit-seeded-from-pid"], s1, fresh_process=False)  # same pid: passes
