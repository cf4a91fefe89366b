"""Any configuration key can be a study factor (list-valued keys, list elements, per-span
values), and a study store opens as a notebook user expects (the README's idioms run here)."""
import re
from pathlib import Path

import numpy as np
import pytest
from test_study import GRID_STUDY, _spec

import vbi
from vbi import ConfigError
from vbi.study import compose_study, load_study, run_study

README = Path(__file__).resolve().parent.parent / "README.md"
SPAN_STUDY = """\
# @package _global_
defaults:
  - override /vehicle: sprung_mass
study:
  design: grid
  factors:
    speed_kmh: {key: speed_kmh, levels: [100.0, 200.0, 300.0]}
    spans: {key: bridge.spans, levels: [[20.0], [25.0]]}
  outputs: [peak_midspan_displacement, daf]
  histories: [midspan_displacement]
  history_dt: 0.01
  report: false
"""
ELEMENT_STUDY = """\
# @package _global_
defaults:
  - override /vehicle: sprung_mass
  - override /bridge: continuous_2x25m
bridge:
  E: [2.87e9, 2.87e9]
study:
  design: grid
  factors:
    first_span: {key: "bridge.spans[0]", range: [20.0, 30.0], n_levels: 2}
    second_E: {key: "bridge.E[1]", levels: [2.0e9, 4.0e9]}
    EI: {key: bridge.I, levels: [[2.9, 2.9], [2.9, 5.8]]}
  outputs: [peak_midspan_displacement]
  report: false
"""


@pytest.fixture(scope="module")
def span_study(tmp_path_factory, dask_cluster):
    d = tmp_path_factory.mktemp("span_study")
    (d / "studies").mkdir()
    (d / "studies" / "span_grid.yaml").write_text(SPAN_STUDY)
    mp = pytest.MonkeyPatch()
    mp.setenv("VBI_STUDY_PATH", str(d / "studies"))
    try:
        run_study(_spec("span_grid", scheduler=dask_cluster), d / "run")
    finally:
        mp.undo()
    return d / "run"


def test_list_valued_levels_run_and_match_direct_runs(span_study):
    st = vbi.open_study(span_study)
    assert st.sizes["sample"] == 6 and set(st.status.values) == {1}
    assert list(st.spans.values) == ["[20.0]", "[25.0]"] * 3          # labels of the list levels
    for i in (0, 3, 5):
        speed, span = float(st.speed_kmh[i]), float(st.spans.values[i].strip("[]"))
        ds = vbi.simulate(vbi.compose(["vehicle=sprung_mass", f"speed_kmh={speed}", f"bridge.spans=[{span}]"]))
        np.testing.assert_allclose(float(st.peak_midspan_displacement[i]), float(ds.peak_midspan_displacement),
                                   rtol=1e-12)
    # a shorter span deflects less under the same load: the factor reached the bridge
    by_span = st.peak_midspan_displacement.groupby("spans").mean()
    assert float(by_span.sel(spans="[20.0]")) < float(by_span.sel(spans="[25.0]"))


def test_list_elements_and_per_span_values_are_factors(studies):
    spec = load_study(compose_study(studies("elements", ELEMENT_STUDY)))
    assert [f.key for f in spec.factors] == ["bridge.spans[0]", "bridge.E[1]", "bridge.I"]
    from vbi.study.design import sample
    from vbi.study.layout import factor_columns
    from vbi.study.spec import apply_values

    X = sample("grid", list(spec.factors), spec.n, spec.seed)
    cols = factor_columns(spec, X)
    cfg = apply_values(spec.base, {f: cols[f.name][-1] for f in spec.factors})
    assert cfg["bridge"]["spans"] == [30.0, 25.0] and cfg["bridge"]["E"] == [2.87e9, 4.0e9]
    assert cfg["bridge"]["I"] == [2.9, 5.8]
    assert spec.base["bridge"]["spans"] == [25.0, 25.0]        # the base run is not modified


@pytest.mark.parametrize("factor,message", [
    ('{key: "bridge.E[1]", levels: [2.0e9]}', r"'bridge.E\[1\]': bridge.E is 2870000000.0, not a list"),
    ('{key: "bridge.spans[3]", levels: [20.0]}', r"'bridge.spans\[3\]': bridge.spans has 2 elements"),
    ('{key: "bridge.spans[", levels: [20.0]}', r"not a configuration key"),
    ('{key: bridge.spans, levels: [[20.0], [-5.0, 20.0]]}', r"bridge.spans\[0\] = -5.0: must be a number > 0"),
    ('{key: bridge.E, scale: [0.5, 2.0]}', r"the base value of bridge.E .* is not a number \(scale one element"),
])
def test_list_factor_values_that_do_not_fit_are_refused(studies, factor, message):
    text = ("# @package _global_\ndefaults:\n  - override /bridge: continuous_2x25m\nbridge:\n  E: 2.87e9\n"
            f"study:\n  design: grid\n  factors:\n    f: {factor}\n")
    if "scale" in factor:
        text = text.replace("E: 2.87e9", "E: [2.87e9, 2.87e9]").replace("design: grid", "design: lhs\n  n: 4")
    with pytest.raises(ConfigError, match=message):
        load_study(compose_study(studies("bad_factor", text)))


def test_a_broken_study_file_only_fails_when_asked_for(studies):
    studies("broken", "study: {design: grid, factors: [unclosed\n")
    good = studies("good", SPAN_STUDY)
    assert load_study(compose_study(good)).n_samples == 6
    with pytest.raises(ConfigError, match=r"broken.yaml: not a readable study file"):
        compose_study("broken")


def test_readme_notebook_idioms_run(span_study):
    """Every line of the README's notebook section, on a real store."""
    text = README.read_text()
    section = text[text.index("### Working with a study in a notebook"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    ns = {"run_dir": str(span_study)}
    exec(compile(code, "README notebook idioms", "exec"), ns)    # noqa: S102 - the documented lines
    st = ns["st"]
    assert "speed_kmh" in st.coords and "spans" in st.coords
    assert int(ns["fast"].sizes["sample"]) == 4                  # 200 and 300 km/h on both spans
    assert set(ns["by_span"].spans.values) == {"[20.0]", "[25.0]"}
    assert float(ns["worst"].daf) == float(st.daf.max())
    assert ns["history"].shape == (st.sizes["time"],) and np.isfinite(ns["history"][0])
    assert list(ns["table"].columns) == ["daf"] and len(ns["table"]) == 6



def test_preset_levels_are_resolved_once_with_the_spec(studies, monkeypatch):
    from vbi.config import preset
    from vbi.study import spec as spec_module

    spec = load_study(compose_study(studies("grid", GRID_STUDY)))
    assert set(spec.presets) == {"solver=coupled", "solver=lagrange"}
    assert spec.presets["solver=coupled"] == preset("solver", "coupled")
    speed, solver, stiffness = spec.factors

    # a worker applies the levels from the spec: composing a preset there would fail here
    def no_compose(group, name):
        raise AssertionError(f"composed {group}={name} for a sample")
    monkeypatch.setattr(spec_module, "preset", no_compose)
    cfg = spec.sample_config({speed: 200.0, solver: "coupled", stiffness: 1.0e6})
    assert cfg["speed_kmh"] == 200.0 and cfg["vehicle"]["stiffness"] == 1.0e6
    assert cfg["solver"] == preset("solver", "coupled")
    cfg["solver"]["name"] = "embs"                                 # a sample's copy, not the spec's
    assert spec.presets["solver=coupled"]["name"] == "coupled"
    assert spec.sample_config({solver: "lagrange"})["solver"] == preset("solver", "lagrange")
