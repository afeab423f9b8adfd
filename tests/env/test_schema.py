"""The output schema: columns, reward terms and every info follow from one declaration."""

import numpy as np
import pytest

from agents.sb3.vec_env import SimpleCarVecEnv
from simplecar_env import SimpleCarEnv
from simplecar_env.reach import OUTPUTS, REWARD_TERMS
from simplecar_env.schema import Field, OutputSchema
from simplecar_env.vector import SimpleCarVectorEnv


def test_the_layout_covers_every_column_once_with_terms_first():
    cols = [OUTPUTS.term(n) for n in OUTPUTS.terms.names]
    assert cols == list(range(len(REWARD_TERMS)))  # the kernel sums columns 0 … N_TERMS − 1
    cols += [OUTPUTS.reward]
    cols += [OUTPUTS.value(n) for n in OUTPUTS.values.names]
    cols += [OUTPUTS.flag(n) for n in OUTPUTS.flags.names]
    assert sorted(cols) == list(range(OUTPUTS.width))


def test_the_single_env_info_is_the_batched_info_of_its_row():
    env = SimpleCarEnv()
    env.reset(seed=3)
    _, reward, terminated, _, info = env.step(np.array([0.7, -0.4]))
    assert tuple(info) == OUTPUTS.info_keys
    venv = SimpleCarVectorEnv(1)
    venv.reset(seed=3)
    _, rewards, terms, _, batched = venv.step(np.array([[0.7, -0.4]]))
    assert reward == rewards[0] and terminated == terms[0]
    for key in (*OUTPUTS.values.names, *OUTPUTS.flags.names):
        assert info[key] == batched[key][0], key
        assert type(info[key]) is (bool if key in OUTPUTS.flags.names else float)
    terms = {k: v[0] for k, v in batched["reward_terms"].items() if not k.startswith("_")}
    assert info["reward_terms"] == terms
    assert sum(info["reward_terms"].values()) == pytest.approx(reward, abs=1e-12)
    _, reset_info = env.reset(seed=3)
    assert tuple(reset_info) == OUTPUTS.reset  # the keys the vector env's reset masks


def test_the_sb3_infos_carry_the_schema_values_and_flags():
    env = SimpleCarVecEnv(3)
    env.reset()
    env.step_async(np.zeros((3, 2)))
    *_, infos = env.step_wait()
    for info in infos:
        assert set(OUTPUTS.values.names + OUTPUTS.flags.names) <= set(info)
        assert info["TimeLimit.truncated"] is False


def test_adding_a_reward_term_is_one_line():
    terms = (*OUTPUTS.terms, Field("heading", "reward", "a new term"))
    schema = OutputSchema(terms, OUTPUTS.values, OUTPUTS.flags, OUTPUTS.terminal)
    assert schema.term("heading") == len(OUTPUTS.terms) and schema.reward == len(terms)
    row = np.arange(schema.width, dtype=float)
    row[schema.flag("is_success")] = 1.0
    reward, terminated, info = schema.single_step(row)
    assert reward == schema.reward and terminated is True
    assert list(info["reward_terms"]) == [*REWARD_TERMS, "heading"]
    assert info["reward_terms"]["heading"] == schema.term("heading")
    assert info["is_success"] is True and info["out_of_bounds"] is True
    assert info["distance"] == schema.value("distance")
    mask = np.ones(1, dtype=bool)
    batched, ended = schema.batched_step(row[None], mask, mask)
    assert batched["reward_terms"]["heading"][0] == schema.term("heading")
    assert batched["reward_terms"]["_heading"] is mask
    assert ended.tolist() == [True] and ended is not batched["is_success"]
    # The SB3 shape: the single env's info, reward_terms included, then the extras, in order.
    extra = {"TimeLimit.truncated": np.array([True]), "b": np.array([2]), "a": np.array([1])}
    (per_env,) = schema.per_env_infos(batched, **extra)
    assert per_env == {**info, "TimeLimit.truncated": True, "b": 2, "a": 1}
    assert list(per_env) == [*info, *extra] and list(per_env["reward_terms"]) == [
        *REWARD_TERMS, "heading"]  # fmt: skip
    assert type(per_env["is_success"]) is bool and type(per_env["b"]) is int
    assert schema.per_env_infos(batched) == [info]  # no extras: the single env's info


def test_names_must_be_unique():
    with pytest.raises(ValueError, match="unique"):
        OutputSchema((Field("a", "", ""), Field("a", "", "")), (), ())
    with pytest.raises(ValueError, match="info keys must be unique"):
        OutputSchema((), (Field("x", "", ""),), (Field("x", "", ""),))
    with pytest.raises(ValueError, match="not reserved"):
        OutputSchema((), (Field("final_info", "", ""),), ())
    for name in ("_x", "a b", "x')\nimport os#"):  # a mask's name; not identifiers
        with pytest.raises(ValueError, match="identifiers"):
            OutputSchema((), (Field(name, "", ""),), ())
    with pytest.raises(ValueError, match="at least one value or flag"):
        OutputSchema((Field("r", "", ""),), (), ())
    with pytest.raises(KeyError, match="no field 'nope'"):
        OUTPUTS.value("nope")
    with pytest.raises(KeyError, match="no field 'distance'"):
        OutputSchema((), OUTPUTS.values, OUTPUTS.flags, terminal=("distance",))


def test_batched_infos_carry_gymnasium_masks_in_its_order():
    n = 4
    out = np.arange(n * OUTPUTS.width, dtype=float).reshape(n, OUTPUTS.width)
    out[:, OUTPUTS.flag("is_success")] = [1.0, 0.0, 0.0, 1.0]
    out[:, OUTPUTS.flag("out_of_bounds")] = 0.0
    stepped, everyone = np.array([False, True, True, False]), np.ones(n, dtype=bool)
    info, ended = OUTPUTS.batched_step(out, stepped, everyone)
    keys = [*OUTPUTS.values.names, *OUTPUTS.flags.names, "reward_terms"]
    assert list(info) == [k for key in keys for k in (key, f"_{key}")]
    for key in keys:
        assert info[f"_{key}"] is (everyone if key in OUTPUTS.reset else stepped), key
    assert list(info["reward_terms"]) == [k for t in REWARD_TERMS for k in (t, f"_{t}")]
    assert ended.tolist() == [True, False, False, True]
    first = OUTPUTS.reset_first(info)
    assert list(first)[:4] == ["distance", "_distance", "is_success", "_is_success"]
    assert first == info  # the same entries, reordered
    reset = OUTPUTS.batched_reset(out, everyone)
    assert list(reset) == ["distance", "_distance", "is_success", "_is_success"]
    assert reset["is_success"].tolist() == [True, False, False, True]
    columns, _ = OUTPUTS.batched_columns(np.ascontiguousarray(out.T), stepped, everyone)
    assert list(columns) == list(info)
    for key in OUTPUTS.values.names + OUTPUTS.flags.names:
        assert np.array_equal(columns[key], info[key]) and columns[key].flags.c_contiguous
    rows = np.array([0, 3])
    OUTPUTS.restarted(info, rows, ~everyone, out)
    assert not info["is_success"].any() and info["_force"] is not stepped
    assert info["_distance"] is everyone and info["reward_terms"]["_time"] is info["_force"]


def test_reset_keys_must_be_values_or_flags():
    with pytest.raises(KeyError, match="nope"):
        OutputSchema(OUTPUTS.terms, OUTPUTS.values, OUTPUTS.flags, reset=("distance", "nope"))
