"""The certifier's steps: typed results that agree with the certificate, the assumption cache keyed by content,
the weight split."""
import dataclasses
import json

import numpy as np
import pytest

from ncskit.verification import (AdaptiveBound, Certificate, FilterGains, ObserverBound, PredictionBound,
                                 TrackingBound, compute_assumptions, lemma2_prediction, theorem1a_observer,
                                 theorem1b_adaptive, theorem2_tracking)


def test_stages_are_typed_and_agree_with_the_certificate(pendulum, cert):
    from ncskit.verification.filters import filter_gains

    asm = compute_assumptions(pendulum)
    checks, observer = theorem1a_observer(pendulum, asm)
    assert isinstance(observer, ObserverBound) and [c.name for c in checks] == ["gain_condition",
                                                                                  "robust_observer_lmi"]
    assert observer.r_e == cert.radii["observer"] and observer.alpha == cert.alpha
    filt = filter_gains(pendulum)
    assert isinstance(filt, FilterGains)
    _, adaptive = theorem1b_adaptive(pendulum, asm, observer, filt)
    assert isinstance(adaptive, AdaptiveBound) and adaptive.adaptive_output == cert.radii["adaptive_output"]
    check, prediction = lemma2_prediction(pendulum, asm, observer)
    assert check.passed and isinstance(prediction, PredictionBound) and prediction.r_p == cert.radii["prediction"]
    tracking = theorem2_tracking(pendulum, asm, prediction)
    assert isinstance(tracking, TrackingBound) and tracking.r_track == cert.radii["tracking"]
    assert cert.constants["controller"]["track_box"] == tracking.track_box.tolist()
    with pytest.raises(dataclasses.FrozenInstanceError):
        observer.r_e = 0.0
    # a failed step hands None to the next ones, which then fail by name
    assert theorem2_tracking(pendulum, asm, None) is None
    check, none = lemma2_prediction(pendulum, asm, None)
    assert none is None and not check.passed


def test_assumption_cache_is_keyed_by_content(pendulum):
    from ncskit.verification.assumptions import _cached

    asm = compute_assumptions(pendulum)
    # gamma, sigma and T do not enter the assumptions: the same result
    assert compute_assumptions(pendulum.with_(adaptation={"gamma": 123.0, "sigma": 0.05}, timing={"T": 0.04})) is asm
    # the projection radius does: a new result with other numbers
    other = compute_assumptions(pendulum.with_(adaptation={"rho": 0.05}))
    assert other is not asm and other.delta_W != asm.delta_W
    assert _cached.cache_info().maxsize == 8 and _cached.cache_info().currsize <= 8


def test_weight_parts_split_and_join(pendulum):
    from ncskit.verification.assumptions import join_weights, weight_parts

    l = pendulum.basis.size
    assert pendulum.adaptation.learn == "f_and_g" and pendulum.regressor_size == 2 * l
    W = np.arange(2 * l, dtype=float)
    Wf, Wg = weight_parts(pendulum, W)
    assert Wf.tolist() == W[:l].tolist() and Wg.tolist() == W[l:].tolist()
    assert join_weights(pendulum, Wf, Wg).tolist() == W.tolist()
    f_only = pendulum.with_(adaptation={"learn": "f_only", "prior": []})
    Wf, Wg = weight_parts(f_only, W[:l])
    assert Wf.tolist() == W[:l].tolist() and not np.any(Wg) and Wg.shape == (l,)


def test_certificate_from_dict_is_from_json(cert, pendulum):
    d = json.loads(cert.to_json())
    back = Certificate.from_dict(d, design=pendulum)
    assert back.to_json() == cert.to_json()
    assert "controller_gains" not in [c.name for c in cert.checks] and len(cert.checks) == 21
