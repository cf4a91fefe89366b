"""Python models for study tests (``study.model: python:study_models:<name>``): closed-form
ground truth for the sensitivity pipeline, and controllable failures for fault tests."""
import os

import numpy as np

A, B = 7.0, 0.1   # Ishigami constants of references.md


def ishigami(values: dict) -> dict:
    x1, x2, x3 = values["x1"], values["x2"], values["x3"]
    return {"y": np.sin(x1) + A * np.sin(x2) ** 2 + B * x3**4 * np.sin(x1)}


def flaky(values: dict) -> dict:
    """Fails for x > 0.5 while the file named by $VBI_TEST_FAIL_FLAG exists."""
    calls = os.environ.get("VBI_TEST_CALLS")
    if calls:
        with open(calls, "a") as fh:   # one line per evaluation: resume must not recompute
            fh.write(f"{values['x']!r}\n")
    flag = os.environ.get("VBI_TEST_FAIL_FLAG", "")
    if values["x"] > 0.5 and flag and os.path.exists(flag):
        raise ValueError(f"x = {values['x']:.3f} > 0.5 while {flag} exists")
    return {"y": 2.0 * values["x"]}
