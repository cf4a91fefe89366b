"""Deterministic profiles (ramp, step, bump), measured CSV profiles, sums of profiles (track.add)
and track.run_in."""
import math

import numpy as np
import pytest

import vbi
from vbi import ConfigError
from vbi.system import plain
from vbi.track import GridProfile, Profile, SumProfile, build_profile
from vbi.track import csv as csv_profile
from vbi.track.bump import Bump
from vbi.track.csv import MeasuredProfile, measured_profile, read_file
from vbi.track.psd import generate_profile
from vbi.track.ramp import Ramp
from vbi.track.step import Step

BUMP = "{type: bump, start_x: 12, length: 1, height: 0.01}"


def _profile(*overrides):
    return build_profile(plain(vbi.compose(list(overrides))))


def _fd(p: Profile, x: np.ndarray, h: float = 1e-5):
    """Central differences of r and r' (error O(h^2) plus round-off ~ eps |r| / h)."""
    rp, drp, _ = p.evaluate(x + h)
    rm, drm, _ = p.evaluate(x - h)
    return (rp - rm) / (2 * h), (drp - drm) / (2 * h)


# ------------------------------------------------------------------------------ shapes
def test_bump_values_and_sign_convention():
    b = Bump(start_x=12.0, length=2.0, height=0.01)
    k = 2 * math.pi / 2.0
    x = np.array([11.0, 12.0, 12.5, 13.0, 13.5, 14.0, 20.0])
    r, dr, ddr = b.evaluate(x)
    # r = -h/2 (1 - cos(k s)): 0 at the start, -h/2 a quarter in, -h (the top: raised) at the centre
    np.testing.assert_allclose(r, [0, 0, -0.005, -0.01, -0.005, 0, 0], rtol=0, atol=1e-17)
    np.testing.assert_allclose(dr, [0, 0, -0.005 * k, 0, 0.005 * k, 0, 0], rtol=0, atol=1e-17)
    # r'' from the right at the start (the wheel's side), 0 from the end on
    np.testing.assert_allclose(ddr, [0, -0.005 * k**2, 0, 0.005 * k**2, 0, 0, 0], rtol=0, atol=1e-16)
    assert r[3] < 0                                          # positive height: raised surface
    assert Bump(12.0, 2.0, -0.01).evaluate(13.0)[0] == pytest.approx(0.01)   # negative height: a dip


def test_ramp_and_step_values():
    p = Ramp(start_x=-5.0, end_x=0.0, height=0.02)
    r, dr, ddr = p.evaluate(np.array([-6.0, -5.0, -2.5, 0.0, 3.0]))
    np.testing.assert_allclose(r, [0, 0, 0.01, 0.02, 0.02], rtol=0, atol=1e-18)
    np.testing.assert_array_equal(dr, [0, 0.004, 0.004, 0, 0])     # right-hand slope at both kinks
    np.testing.assert_array_equal(ddr, 0.0)
    s = Step(start_x=3.0, height=-0.005)
    r, dr, ddr = s.evaluate(np.array([2.999, 3.0, 10.0]))
    np.testing.assert_array_equal(r, [0, -0.005, -0.005])            # the value after the step at it
    np.testing.assert_array_equal(dr, 0.0)
    np.testing.assert_array_equal(ddr, 0.0)


@pytest.mark.parametrize("p,kinks", [
    (Bump(12.0, 1.5, 0.01), (12.0, 13.5)),
    (Ramp(-2.0, 3.0, -0.02), (-2.0, 3.0)),
    (Step(1.0, 0.005), (1.0,)),
])
def test_derivatives_match_finite_differences_away_from_kinks(p, kinks):
    x = np.linspace(-5.0, 20.0, 2001)
    x = x[np.min(np.abs(x[:, None] - np.array(kinks)[None, :]), axis=1) > 1e-3]
    r, dr, ddr = p.evaluate(x)
    fd1, fd2 = _fd(p, x)
    # h = 1e-5: truncation h^2/6 |r'''| ~ 1e-12 and round-off 1e-16 * 0.01 / 1e-5 ~ 1e-13 (r'),
    # 1e-16 * 0.06 / 1e-5 ~ 1e-12 (r'') -- far below the tolerances
    np.testing.assert_allclose(fd1, dr, rtol=0, atol=1e-8)
    np.testing.assert_allclose(fd2, ddr, rtol=0, atol=1e-6)


@pytest.mark.parametrize("p,omega_max,smoothness", [
    (Bump(0.0, 0.5, 0.01), 2 * math.pi / 0.5, 2),
    (Ramp(0.0, 4.0, 0.01), 2 * math.pi / 4.0, 1),
    (Step(0.0, 0.01), 0.0, 0),
])
def test_omega_max_smoothness_and_variance(p, omega_max, smoothness):
    assert p.omega_max == pytest.approx(omega_max, rel=1e-15)
    assert p.smoothness == smoothness
    assert p.variance == 0.0 and p.run_in == 0.0
    assert isinstance(p, Profile)
    for a in p.evaluate(np.zeros((2, 3))):
        assert a.shape == (2, 3)
    assert all(np.shape(a) == () for a in p.evaluate(0.3))


def test_grid_profiles_are_profiles_and_continuous():
    p = generate_profile(6, 1, n_grid=2**15)
    assert isinstance(p, GridProfile) and isinstance(p, Profile)
    assert p.smoothness == math.inf and p.run_in == 0.0
    p.check_run(-1e6, 1e6)                                   # a PSD profile serves any path
    with pytest.raises(TypeError):
        Profile()                                            # the abstract interface


@pytest.mark.parametrize("kwargs,message", [
    ({"start_x": 0.0, "length": -1.0, "height": 0.01}, r"track.length = -1.0: must be a number > 0"),
    ({"start_x": 0.0, "length": 0.0, "height": 0.01}, r"track.length = 0.0: must be a number > 0"),
    ({"start_x": math.inf, "length": 1.0, "height": 0.01}, r"track.start_x = inf: must be a number"),
    ({"start_x": 0.0, "length": 1.0, "height": math.nan}, r"track.height = nan: must be a number"),
    ({"start_x": 0.0, "length": 1.0, "height": None}, r"track.height = None: must be a number"),
])
def test_bump_validation(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Bump(**kwargs)


@pytest.mark.slow
def test_shape_validation_through_the_configuration():
    with pytest.raises(ConfigError, match=r"^track.length = -1: must be a number > 0"):
        _profile("track=bump", "track.length=-1")
    with pytest.raises(ConfigError, match=r"^track.end_x = 2.0: must be a number > track.start_x = 3.0"):
        _profile("track=ramp", "track.start_x=3", "track.end_x=2")
    with pytest.raises(ConfigError, match=r"^track.height = 'big': must be a number"):
        _profile("track=step", "track.height=big")
    assert _profile("track=bump", "track.height=0").evaluate(12.5)[0] == 0.0   # zero height: flat, allowed


# ------------------------------------------------------------------------------ presets
@pytest.mark.parametrize("preset,cls", [("bump", Bump), ("ramp", Ramp), ("step", Step), ("csv", MeasuredProfile)])
def test_new_presets_compose_and_build(preset, cls):
    cfg = plain(vbi.compose([f"track={preset}"]))
    assert cfg["track"]["type"] == preset and cfg["track"]["add"] == []
    p = build_profile(cfg)
    assert type(p) is cls
    assert p.run_in == cfg["track"]["run_in"] >= 0.0
    p.check_run(-20.75 - p.run_in, 25.0)                     # the rail car's path on the 25 m bridge


@pytest.mark.slow
def test_preset_defaults():
    b = _profile("track=bump")
    assert (b.start_x, b.length, b.height) == (12.0, 1.0, 0.01)
    assert b.evaluate(12.5)[0] == pytest.approx(-0.01)       # raised 10 mm at midspan
    s = _profile("track=step")
    assert s.run_in == 5.0 and s.evaluate(0.0)[0] == 0.005
    m = _profile("track=csv")
    assert (m.x[0], m.x[-1]) == (-100.0, 300.0) and m.omega_max == pytest.approx(math.pi / 0.25)


# ------------------------------------------------------------------------------ sums and run_in
@pytest.mark.slow
def test_psd_plus_bump_is_the_sum_and_keeps_the_variance():
    psd = _profile("track=class5")
    total = _profile("track=class5", f"track.add=[{BUMP}]")
    assert isinstance(total, SumProfile) and total.parts[0] is psd
    x = np.random.default_rng(4).uniform(-30.0, 60.0, 5000)
    x[:3] = (12.0, 12.5, 13.0)
    got = total.evaluate(x)
    for g, a, b in zip(got, psd.evaluate(x), Bump(12.0, 1.0, 0.01).evaluate(x)):
        np.testing.assert_array_equal(g, a + b)
    assert total.variance == psd.variance
    assert total.omega_max == max(psd.omega_max, 2 * math.pi) == psd.omega_max
    assert total.smoothness == 2


@pytest.mark.slow
def test_sum_at_the_top_level_and_of_several():
    p = _profile("track=bump", "track.add=[{type: psd, irregularity_class: 6}, {type: ramp, start_x: 0, end_x: 2, "
                 "height: 0.01}, {type: step, start_x: 20, height: 0.001}]")
    assert [type(q).__name__ for q in p.parts] == ["Bump", "GridProfile", "Ramp", "Step"]
    assert p.variance == p.parts[1].variance > 0
    assert p.omega_max == p.parts[1].omega_max > 2 * math.pi      # the PSD's 12.56 rad/m beats the 1 m bump
    assert p.smoothness == 0


@pytest.mark.slow
def test_run_in_is_carried_and_checked():
    assert _profile("track=class4").run_in == 0.0
    p = _profile("track=class4", "track.run_in=30")
    assert p.run_in == 30.0 and p.r is _profile("track=class4").r   # a copy sharing the cached arrays
    assert _profile("track=bump", f"track.add=[{BUMP}]", "track.run_in=2.5").run_in == 2.5
    with pytest.raises(ConfigError, match=r"^track.run_in = -1: must be a number >= 0"):
        _profile("track=bump", "track.run_in=-1")


@pytest.mark.parametrize("add,message", [
    ("[{type: bump, start_x: 12, lenght: 1, height: 0.01}]",
     r"^track.add\[0\].lenght: unknown key; did you mean track.add\[0\].length\?"),
    (f"[{BUMP}, {{type: psd, irregularity_clas: 4}}]",
     r"^track.add\[1\].irregularity_clas: unknown key; did you mean track.add\[1\].irregularity_class\?"),
    ("[{type: bumb, start_x: 12, length: 1, height: 0.01}]",
     r"^track.add\[0\].type = 'bumb': must be one of bump, csv, psd, ramp, smooth, step; did you mean bump\?"),
    (f"[{{type: bump, start_x: 12, length: 1, height: 0.01, add: [{BUMP}]}}]",
     r"^track.add\[0\].add: an added profile cannot add profiles itself"),
    ("[{type: bump, start_x: 12, length: 1, height: 0.01, run_in: 3}]",
     r"^track.add\[0\].run_in: the run-in belongs to the whole track; set track.run_in"),
    ("[{start_x: 12, length: 1, height: 0.01}]", r"^track.add\[0\].type: missing"),
    ("[3]", r"^track.add\[0\] = 3: must be a profile node"),
    ("bump", r"^track.add = 'bump': must be a list of profile nodes"),
])
@pytest.mark.slow
def test_added_profiles_are_checked_at_composition(add, message):
    with pytest.raises(ConfigError, match=message):
        vbi.compose(["track=class4", f"track.add={add}"])


@pytest.mark.slow
def test_added_profile_values_are_checked_with_their_key():
    with pytest.raises(ConfigError, match=r"^track.add\[0\].length = -0.5: must be a number > 0"):
        _profile("track=class4", "track.add=[{type: bump, start_x: 1, length: -0.5, height: 0.01}]")
    with pytest.raises(ConfigError, match=r"^track.add\[0\].omega_u = 1.0: must be a finite number > "
                                          r"track.add\[0\].omega_l = 2.0"):
        _profile("track=bump", "track.add=[{type: psd, irregularity_class: 5, omega_l: 2, omega_u: 1}]")


# ------------------------------------------------------------------------------ check_run
@pytest.mark.slow
def test_check_run_refuses_features_off_the_path():
    Bump(12.0, 1.0, 0.01).check_run(0.0, 25.0)
    Bump(24.5, 1.0, 0.01).check_run(0.0, 25.0)             # partly on the path: met
    with pytest.raises(ConfigError, match=r"^track.start_x = 30, track.length = 1: the bump lies wholly outside "
                                          r"the wheels' path \[0, 25\] m"):
        Bump(30.0, 1.0, 0.01).check_run(0.0, 25.0)
    with pytest.raises(ConfigError, match=r"^track.length = 40: the bump is longer than the wheels' path"):
        Bump(-5.0, 40.0, 0.01).check_run(0.0, 25.0)
    with pytest.raises(ConfigError, match=r"^track.start_x = -5, track.end_x = 0: the ramp lies wholly outside .*"
                                          r"track.run_in starts the vehicle further before the bridge"):
        Ramp(-5.0, 0.0, 0.02).check_run(0.0, 25.0)
    Ramp(-5.0, 0.0, 0.02).check_run(-10.0, 25.0)
    with pytest.raises(ConfigError, match=r"^track.start_x = 0: the step lies wholly outside"):
        Step(0.0, 0.005).check_run(0.0, 25.0)               # the wheel starts on it: never crosses it
    total = _profile("track=class4", "track.add=[{type: bump, start_x: 40, length: 1, height: 0.01}]")
    with pytest.raises(ConfigError, match=r"^track.add\[0\].start_x = 40, track.add\[0\].length = 1: the bump"):
        total.check_run(0.0, 25.0)


def test_check_run_refuses_a_file_too_short(tmp_path):
    f = tmp_path / "short.csv"
    f.write_text("x,r\n" + "".join(f"{x},0.0\n" for x in range(0, 21)))
    p = measured_profile(str(f))
    p.check_run(0.0, 20.0)
    for lo, hi in ((-1.0, 20.0), (0.0, 25.0)):
        with pytest.raises(ConfigError) as exc:
            p.check_run(lo, hi)
        msg = str(exc.value)
        assert msg.startswith(f"track.file = '{f}': covers x = [0, 20] m, too short for the wheels' path "
                              f"[{lo:g}, {hi:g}] m")


# ------------------------------------------------------------------------------ CSV
def _smooth(x):
    return 3e-3 * np.sin(0.8 * x) + 2e-3 * np.cos(0.3 * x + 1.0)


def _write(path, x, r, header="x,r", fmt=repr):
    path.write_text(header + "\n" + "".join(f"{fmt(float(a))},{fmt(float(b))}\n" for a, b in zip(x, r)))
    return str(path)


def test_csv_round_trip(tmp_path):
    h = 0.1
    x = np.round(np.arange(-20.0, 60.0 + h / 2, h), 10)
    p = build_profile({"track": {"type": "csv", "file": _write(tmp_path / "p.csv", x, _smooth(x))}})
    assert p.smoothness == math.inf and p.variance == 0.0 and p.omega_max == pytest.approx(math.pi / h)
    xe = np.random.default_rng(1).uniform(-19.0, 59.0, 4000)         # 1 m clear of the not-a-knot ends
    r, dr, ddr = p.evaluate(xe)
    # cubic spline interpolation error (Hall & Meyer): |f - s| <= 5/384 h^4 M, |f' - s'| <= h^3 M / 24,
    # |f'' - s''| <= 3/8 h^2 M with M = max |f''''| <= 3e-3 0.8^4 + 2e-3 0.3^4; a factor 10 of margin
    # covers the not-a-knot ends' influence, which decays geometrically into the interior
    M = 3e-3 * 0.8**4 + 2e-3 * 0.3**4
    exact = (_smooth(xe), 3e-3 * 0.8 * np.cos(0.8 * xe) - 2e-3 * 0.3 * np.sin(0.3 * xe + 1.0),
             -3e-3 * 0.64 * np.sin(0.8 * xe) - 2e-3 * 0.09 * np.cos(0.3 * xe + 1.0))
    for got, want, bound in zip((r, dr, ddr), exact, (5 / 384 * h**4 * M, h**3 * M / 24, 3 / 8 * h**2 * M)):
        assert np.max(np.abs(got - want)) < 10 * bound
    # at the knots the spline returns the file's values exactly; outside the file r is held, r' = r'' = 0
    np.testing.assert_array_equal(p.evaluate(x[::50])[0], _smooth(x[::50]))
    r_out, dr_out, ddr_out = p.evaluate(np.array([-25.0, 60.0, 80.0]))
    np.testing.assert_allclose(r_out, _smooth(np.array([-20.0, 60.0, 60.0])), rtol=0, atol=1e-18)
    np.testing.assert_array_equal(dr_out, 0.0)
    np.testing.assert_array_equal(ddr_out, 0.0)
    assert p.evaluate(np.zeros((3, 2)))[2].shape == (3, 2)


def test_csv_mm_unit_and_extra_columns(tmp_path):
    x = np.arange(0.0, 30.0, 0.5)
    f_m = _write(tmp_path / "m.csv", x, _smooth(x))
    rows = "".join(f"{i},{float(a)!r},{float(b) * 1e3!r},ok\n" for i, (a, b) in enumerate(zip(x, _smooth(x))))
    (tmp_path / "mm.csv").write_text("# a comment line\n\nchainage, x , r,quality\n" + rows)
    pm = build_profile({"track": {"type": "csv", "file": f_m, "unit": "m"}})
    pmm = build_profile({"track": {"type": "csv", "file": str(tmp_path / "mm.csv"), "unit": "mm"}})
    xe = np.linspace(0.0, 29.5, 777)
    for a, b in zip(pm.evaluate(xe), pmm.evaluate(xe)):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-15)       # the mm -> m rounding only
    with pytest.raises(ConfigError, match=r"^track.unit = 'cm': must be one of m, mm"):
        build_profile({"track": {"type": "csv", "file": f_m, "unit": "cm"}})


def test_csv_band_pass(tmp_path):
    h, lo, hi = 0.05, 0.5, 10.0                       # band: wavelengths 12.6 m .. 0.63 m
    x = np.round(np.arange(0.0, 400.0 + h / 2, h), 10)
    path = tmp_path / "band.csv"
    far = (x > 40.0) & (x < 360.0)                    # over 3 longest wavelengths 2 pi / omega_l from the ends
    node = {"type": "csv", "file": str(path), "omega_l": lo, "omega_u": hi}
    for omega, gain in ((2.0, 1.0), (40.0, 0.0), (0.1, 0.0)):
        r = 1e-3 * np.sin(omega * x + 0.3)
        _write(path, x, r)
        p = build_profile({"track": node})
        assert p.omega_max == hi
        # filtfilt gain 1 / (1 + (omega_l/Omega)^8) / (1 + (Omega/omega_u)^8): 1 - 2e-5 at 2 rad/m, 1.5e-5 at
        # 40 and 2.6e-6 at 0.1 rad/m; the start-up transients have decayed below 1e-4 of the amplitude here
        err = np.max(np.abs(p.evaluate(x[far])[0] - gain * r[far]))
        assert err < 1e-3 * 1e-3, (omega, err)
    with pytest.raises(ConfigError, match=r"^track.omega_u = 0.4: must be a number > track.omega_l = 0.5"):
        build_profile({"track": {**node, "omega_u": 0.4}})
    with pytest.raises(ConfigError, match=r"^track.omega_l = 100: must be < pi / dx = 62.83"):
        build_profile({"track": {**node, "omega_l": 100.0, "omega_u": None}})


BAD_FILES = [
    ("x,z\n0,0\n1,0\n2,0\n3,0\n", 1, r"the header 'x,z' must name the columns x and r"),
    ("0,0\n1,0\n2,0\n3,0\n", 1, r"the header '0,0' must name the columns x and r"),
    ("x,r,x\n0,0,0\n", 1, r"must name the columns x and r, each once"),
    ("# comment\nx,r\n0,0\n1,0\n2\n3,0\n", 5, r"1 fields, the header has 2"),
    ("x,r\n0,0\n1,abc\n2,0\n3,0\n", 3, r"r = 'abc' is not a number"),
    ("x,r\n0,0\n1,0\n2,nan\n3,0\n", 4, r"r = 'nan' is not a finite number"),
    ("x,r\n0,0\ninf,0\n2,0\n3,0\n", 3, r"x = 'inf' is not a finite number"),
    ("x,r\n0,0\n1,0\n1,0\n3,0\n", 4, r"x = 1 repeats x = 1.0 of line 3; x must increase strictly"),
    ("x,r\n0,0\n2,0\n1,0\n3,0\n", 4, r"x = 1 is below x = 2.0 of line 3"),
    ("x,r\n0,0\n1,0\n2,0\n", 4, r"the file ends after 3 data lines; at least 4 are needed"),
    ("", 0, r"no header line"),
]


@pytest.mark.parametrize("text,line,message", BAD_FILES)
def test_malformed_files_name_the_file_and_the_line(tmp_path, text, line, message):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ConfigError, match=message) as exc:
        build_profile({"track": {"type": "csv", "file": str(f)}})
    assert str(exc.value).startswith(f"track.file = '{f}': line {line}: ")


def test_missing_file_and_bad_file_key(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=rf"^track.file = 'nope.csv': no such file \({tmp_path}/nope.csv; a relative "
                                          "path is relative to the current directory"):
        build_profile({"track": {"type": "csv", "file": "nope.csv"}})
    with pytest.raises(ConfigError, match=r"^track.add\[0\].file = None: must be the path of a CSV file"):
        _profile("track=class4", "track.add=[{type: csv}]")
    with pytest.raises(ConfigError, match=r"^track.file = 'pkg://no_such_package_x/p.csv': no such package"):
        build_profile({"track": {"type": "csv", "file": "pkg://no_such_package_x/p.csv"}})


def test_csv_relative_path_and_cache(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    x = np.arange(0.0, 10.0, 1.0)
    _write(tmp_path / "rel.csv", x, _smooth(x))
    a = read_file("rel.csv")
    assert read_file(str(tmp_path / "rel.csv")) is a                     # one read per file version
    assert all(not arr.flags.writeable for arr in a)
    with pytest.raises(ValueError):
        a[1][0] = 1.0
    _write(tmp_path / "rel.csv", x, 2 * _smooth(x), fmt=lambda v: f"{v:.17e}")   # edited: a new size
    b = read_file("rel.csv")
    assert b is not a and np.array_equal(b[1], 2 * _smooth(x))
    assert csv_profile.MIN_POINTS == 4
