"""PSD families beside the thesis's: FRA classes 1-6, the German high-speed spectra and ISO 8608
road classes.  Each generated profile carries its PSD's band integral as its variance."""
import math

import pytest

import vbi
from vbi import ConfigError
from vbi.track.psd import FAMILIES, FRA, GERMAN, ISO8608, band_variance, generate_profile, psd

BANDS = {"thesis": (0.0209, 12.5664), "fra": (0.020614, 4.1228), "german": (0.052360, 6.2832),
         "iso8608": (0.069115, 17.781)}
CASES = [(f, c) for f, classes in FAMILIES.items() for c in classes]


@pytest.mark.parametrize("family,cls", CASES)
def test_profile_variance_equals_the_band_integral_of_its_psd(family, cls):
    lo, hi = BANDS[family]
    p = generate_profile(cls, 3, lo, hi, 3540, 2**15, family=family)
    # the cell integrals are exact: what remains is quad's own tolerance on the steep low end
    assert p.variance == pytest.approx(band_variance(cls, lo, hi, family=family), rel=1e-6)
    assert p.omegas.min() >= lo and p.omegas.max() <= hi * (1 + 1e-12)


def test_iso8608_variance_in_closed_form_and_a_factor_4_between_classes():
    n0, n1, n2 = 0.1, 0.011, 2.83      # cycle/m: G_d(n0) (n0/n)^2 integrates to G0 n0^2 (1/n1 - 1/n2)
    lo, hi = 2 * math.pi * n1, 2 * math.pi * n2
    var = {c: generate_profile(c, 1, lo, hi, 3540, 2**15, family="iso8608").variance for c in ISO8608}
    # within 1e-6: the harmonics' cells start at the first multiple of dOmega above the band's edge
    # minus half a cell, which leaves a sliver of the steep 1/Omega^2 low end out (3e-7 here)
    assert var["A"] == pytest.approx(16e-6 * n0**2 * (1 / n1 - 1 / n2), rel=1e-6)
    assert math.sqrt(var["A"]) == pytest.approx(3.806e-3, rel=1e-3)
    for a, b in zip("ABCDEFG", "BCDEFGH"):
        assert var[b] / var[a] == pytest.approx(4.0, rel=1e-12)


def test_fra_and_german_spectra_values_and_order():
    # S(1 rad/m) of FRA class 6: k A_v Omega_c^2 / (1 (1 + Omega_c^2)), A_v = 0.0339 cm^2 rad/m
    assert float(psd(1.0, 6, "fra")) == pytest.approx(0.25 * 0.0339e-4 * 0.8245**2 / (1 + 0.8245**2), rel=1e-12)
    lo, hi = BANDS["fra"]
    v = [band_variance(c, lo, hi, family="fra") for c in FRA]
    assert all(a > b for a, b in zip(v, v[1:]))           # class 1 worst, 6 best
    lo, hi = BANDS["german"]
    assert band_variance("high", lo, hi, family="german") / band_variance("low", lo, hi, family="german") == \
        pytest.approx(1.080e-6 / 4.032e-7, rel=1e-9)
    assert GERMAN["low"]["Omega_c"] == 0.8246 and GERMAN["low"]["Omega_r"] == 0.0206


@pytest.mark.parametrize("preset,rms_mm", [("fra4", 25.04), ("fra6", 6.287), ("german_low", 2.570),
                                           ("german_high", 4.206), ("iso8608_c", 15.23), ("class4", 29.30)])
def test_presets_run_and_record_the_profile_rms(preset, rms_mm):
    ds = vbi.simulate(vbi.compose(["vehicle=sprung_mass", f"track={preset}", "speed_kmh=80"]))
    assert float(ds.irregularity_rms) * 1e3 == pytest.approx(rms_mm, rel=1e-3)
    assert ds.irregularity_rms.attrs["units"] == "m"


@pytest.mark.parametrize("overrides,message", [
    (["track=fra4", "track.family=fr"], r"track.family = 'fr': must be one of thesis, fra, german, iso8608; "
                                        r"did you mean fra\?"),
    (["track=fra4", "track.irregularity_class=7"], r"track.irregularity_class = 7: must be one of 1, 2, 3, 4, 5, 6 "
                                                   r"\(family fra\)"),
    (["track=iso8608_c", "track.irregularity_class=Z"], r"must be one of A, B, C, D, E, F, G, H \(family iso8608\)"),
    (["track=german_low", "track.irregularity_class=4"], r"must be one of low, high \(family german\)"),
])
def test_bad_family_or_class_names_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message):
        vbi.simulate(vbi.compose(overrides))
