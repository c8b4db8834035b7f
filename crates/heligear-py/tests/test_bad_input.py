"""Bad input from Python never crashes the interpreter: it raises ConfigError
(or TypeError/ValueError for wrong argument types) naming the key."""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest

import heligear
from conftest import BASELINE


def config_error(f: Any, *args: Any, **kwargs: Any) -> heligear.ConfigError:
    with pytest.raises(heligear.ConfigError) as info:
        f(*args, **kwargs)
    return info.value


def base_dict() -> dict[str, Any]:
    return heligear.load_config(BASELINE).to_dict()


class Opaque:
    def __repr__(self) -> str:
        return "<opaque>"


@pytest.mark.parametrize(
    ("value", "type_name", "shown"),
    [
        (None, None, "None"),
        (1 + 2j, "complex", "(1+2j)"),
        (b"25", "bytes", "b'25'"),
        ({25}, "set", "{25}"),
        (Opaque(), "Opaque", "<opaque>"),
        (2**70, None, str(2**70)),
        (-(2**63) - 1, None, str(-(2**63) - 1)),
    ],
)
def test_unconvertible_values_name_their_key(value: Any, type_name: str | None, shown: str) -> None:
    d = base_dict()
    d["operating"]["speed_rpm"] = value
    e = config_error(heligear.Config.from_dict, d, "x.toml")
    assert str(e).startswith("x.toml: operating.speed_rpm: ")
    assert str(e).endswith(f", got {shown}")
    assert e.key == "operating.speed_rpm"
    if type_name:
        assert f"unsupported Python type `{type_name}`" in str(e)
    config = heligear.load_config(BASELINE)
    e2 = config_error(config.set, "operating.speed_rpm", value)
    assert str(e2) == str(e).replace("x.toml", str(BASELINE))


def test_list_items_are_named_by_index() -> None:
    d = base_dict()
    d["sweep"] = {"pitch_error.scale": [0, 1, None]}
    e = config_error(heligear.Config.from_dict, d)
    assert str(e) == (
        '<dict>: sweep.pitch_error.scale[2]: expected a value (TOML has no null; leave the key out instead), got None'
    )
    config = heligear.load_config(BASELINE)
    e = config_error(heligear.sweep, config, {"pitch_error.scale": [0, object]})
    assert e.key == "sweep.pitch_error.scale[1]"


def test_self_containing_lists_and_deep_nesting_are_refused() -> None:
    loop: list[Any] = [1]
    loop.append(loop)
    config = heligear.load_config(BASELINE)
    e = config_error(config.set, "sweep.pitch_error.scale", loop)
    assert "nested too deeply" in str(e)
    deep: dict[str, Any] = {}
    d = deep
    for _ in range(200):
        d["t"] = {}
        d = d["t"]
    e = config_error(heligear.Config.from_dict, {"a": deep})
    assert "nested too deeply (more than 64 levels)" in str(e)


def test_non_string_keys_and_non_dicts_are_refused() -> None:
    d = base_dict()
    d["operating"][3] = 1
    e = config_error(heligear.Config.from_dict, d)
    assert str(e) == "<dict>: operating: table keys must be strings, not `int`, got 3"
    for bad in ([1, 2], "operating.speed_rpm = 1", 3, None):
        e = config_error(heligear.Config.from_dict, bad)
        assert str(e).startswith("<dict>: expected a dict of the config's tables, got ")
        assert e.key is None
    assert str(config_error(heligear.Config.from_dict, {})) == "<dict>: the config is empty"
    config = heligear.load_config(BASELINE)
    e = config_error(heligear.sweep, config, [("pitch_error.scale", [1])])
    assert e.key == "sweep"


def test_nan_and_infinities_reach_the_core_checks() -> None:
    for value in (float("nan"), float("inf"), float("-inf")):
        d = base_dict()
        del d["sweep"]
        d["mesh"]["damping_ratio"] = value
        e = config_error(heligear.Config.from_dict(d).validate)
        assert e.key == "mesh.damping_ratio"
        assert str(e).startswith("<dict>: mesh.damping_ratio: expected a damping ratio in [0, 1)")


def test_a_set_value_of_more_than_one_toml_value_is_refused() -> None:
    # The text past the first value would be keys of their own, dropped.
    config = heligear.load_config(BASELINE)
    e = config_error(config.set, "operating.speed_rpm", "3000\npinion.teeth=3")
    assert e.key == "operating.speed_rpm"
    assert "more than one TOML value" in str(e)
    assert config.get("operating.speed_rpm") == 1500
    assert config.get("pinion.teeth") == 25


def test_wrong_argument_types_raise_type_error() -> None:
    config = heligear.load_config(BASELINE)
    with pytest.raises(TypeError):
        heligear.simulate("configs/baseline.toml")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        heligear.load_config(3)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        config.set(3, 1)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        heligear.Config.from_toml(b"a = 1")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        heligear.sweep(config, jobs="2")  # type: ignore[arg-type]


def test_forged_pickles_raise_value_error() -> None:
    r = heligear.simulate(heligear.load_config(BASELINE))
    fn, (state,) = r.__reduce__()
    for key, value in [("format", 99), ("time", "not an array"), ("acceleration", []), ("metrics", [1.0])]:
        forged = dict(state)
        forged[key] = value
        with pytest.raises(ValueError, match="not a heligear state"):
            fn(forged)
    forged = dict(state)
    del forged["row"]
    with pytest.raises(ValueError, match="`row` is missing"):
        fn(forged)
    # Lengths that do not fit one another: a shortened frequency axis, a
    # 2-entry final state (with the state series of the old states, none),
    # a Poincaré section of 3 columns, and 2**63 recorded periods (whose
    # sample count wraps to 0).
    old = {k: v for k, v in state.items() if k != "state"}
    for base, key, value in [
        (state, "spectrum_frequency_hz", np.asarray(state["spectrum_frequency_hz"])[:-1]),
        (old, "final_state", np.zeros(2)),
        (state, "poincare", np.zeros((5, 3))),
        (state, "recorded_mesh_periods", 2**63),
    ]:
        forged = dict(base)
        forged[key] = value
        with pytest.raises(ValueError, match="not a heligear state"):
            fn(forged)
    assert pickle.loads(pickle.dumps(r)).summary_row == r.summary_row


def test_a_fifo_or_a_device_as_a_config_is_refused_at_once(tmp_path: Any) -> None:
    import os

    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    for path in [fifo, "/dev/zero"]:
        e = config_error(heligear.load_config, path)
        assert "not a regular file" in str(e)
