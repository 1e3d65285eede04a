"""Small things users hit (issue 24): every option has help text, ``show --json``."""

from __future__ import annotations

import argparse
import json

import pytest

from motionfx.cli import build_parser, main
from motionfx.presets import resolve_preset


def _actions(parser: argparse.ArgumentParser, command: str = "motionfx"):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, name)
        else:
            yield command, action


def test_every_option_and_argument_has_help_text():
    actions = list(_actions(build_parser()))
    assert len(actions) > 100  # the walk reaches every command's options
    missing = [
        (command, action.option_strings or action.dest)
        for command, action in actions
        if not (action.help or "").strip() or action.help == argparse.SUPPRESS
    ]
    assert missing == []


@pytest.mark.parametrize("name", ["zoom-in", "funny-eye"])
def test_show_json_is_the_schedule(name, capsys):
    assert main(["show", name, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    preset = resolve_preset(name)
    assert (doc["name"], doc["fps"], doc["size"]) == (name, preset.fps, [*preset.reference_size])
    assert len(doc["layers"]) == len(preset.layers)
    for layer, schedule in zip(doc["layers"], preset.layer_schedules(preset.reference_size)):
        assert [f["frame"] for f in layer["frames"]] == list(range(len(schedule)))
        for frame in layer["frames"]:
            for axis, (a, b, c) in (("x", ("u0", "u1", "x_U")), ("y", ("v0", "v2", "y_V"))):
                flow = frame[axis]
                if flow is None or flow[b] == 0:
                    continue
                # the fixed point of u(x) = u0 + u1 x, where the flow vanishes
                assert flow[c] == pytest.approx(-flow[a] / flow[b], rel=1e-9)
    moving = [f for f in doc["layers"][0]["frames"] if f["x"] is not None]
    assert moving, "the schedule moves"
