"""The robust standard deviation the analyses share."""

from __future__ import annotations

import numpy as np
import pytest

from iaso.stats import robust_sd


def test_the_robust_sd_of_gaussian_noise_is_its_sd_and_ignores_a_few_outliers():
    rng = np.random.default_rng(0)
    x = rng.normal(3.0, 0.5, 20000)
    assert robust_sd(x) == pytest.approx(0.5, rel=0.02)
    x[:100] = 1e6  # half a per cent of wild values
    assert robust_sd(x) == pytest.approx(0.5, rel=0.03)
    cols = np.stack([x, 2 * x], axis=1)
    np.testing.assert_allclose(robust_sd(cols, axis=0), [robust_sd(x), 2 * robust_sd(x)])
    assert robust_sd([1.0, 2.0, 4.0]) == pytest.approx(1.4826)  # median 2, MAD 1
