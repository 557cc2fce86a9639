"""The adaptive campaign's learner on functions whose answer is known: the domain's map to the
unit cube, the acquisitions against a space-filling design of the same size, the batch, and the
trip classifier's refusals."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vivrig.campaign.adaptive_spec import AdaptiveSpec
from vivrig.campaign.learner import Domain, accuracy, fit_regressor, propose


def _spec(**kw) -> AdaptiveSpec:
    base = {"parameters": {"A_star": [0.1, 1.2], "V_r": [4.0, 8.0]}, "learn": "C_lv", "seed": 1}
    return AdaptiveSpec.model_validate(base | kw)


def _clv(X: np.ndarray) -> np.ndarray:
    """A C_lv-like surface: a positive lobe about V_r 5.5 falling through zero along a curved
    contour, and a small bump at A* 0.3, V_r 7 that bends the contour there."""
    a, v = X[:, 0], X[:, 1]
    a0 = 0.5 + 0.3 * np.exp(-((v - 5.5) ** 2) / 0.5)
    lobe = 1.2 * (a0 - a) * np.exp(-0.15 * (v - 5.5) ** 2)
    return lobe + 0.6 * np.exp(-((a - 0.3) ** 2 + (v - 7.0) ** 2) / 0.1)


def _first_crossing(a: np.ndarray, f: np.ndarray) -> float:
    i = np.flatnonzero((f[:-1] > 0) & (f[1:] <= 0))
    return float(a[i[0]]) if i.size else 2.0  # none: off by more than the domain


def _contour_error(gp, dom: Domain) -> float:
    """RMS over 41 V_r of the model's first C_lv = 0 crossing in A* against the surface's."""
    a = np.linspace(0.1, 1.2, 400)
    errs = []
    for v in np.linspace(4.0, 8.0, 41):
        X = np.column_stack([a, np.full_like(a, v)])
        errs.append(_first_crossing(a, gp.predict(dom.to_unit(X))) - _first_crossing(a, _clv(X)))
    return float(np.sqrt(np.mean(np.square(errs))))


def _learn(spec: AdaptiveSpec, n: int) -> tuple[np.ndarray, np.ndarray]:
    dom = Domain.of(spec)
    U = dom.sobol(spec.initial_runs, spec.seed)
    y = _clv(dom.from_unit(U))
    r = 1
    while len(U) < n:
        p = propose(dom, spec, U, y, U, np.zeros(len(U), bool), spec.batch, 7919 * spec.seed + r)
        U = np.vstack([U, p.points])
        y = np.append(y, _clv(dom.from_unit(p.points)))
        r += 1
    return U, y


@settings(max_examples=60, deadline=None)
@given(a=st.floats(0.1, 1.2), v=st.floats(4.0, 8.0), z=st.floats(1e-3, 10.0))
def test_the_unit_cube_map_round_trips_and_log_ranges_stay_positive(a, v, z):
    spec = AdaptiveSpec.model_validate({
        "parameters": {"A_star": [0.1, 1.2], "V_r": [4.0, 8.0], "structure.zeta_c": {"range": [1e-3, 10.0], "log": True}},
        "learn": "A_D",
    })  # fmt: skip
    dom = Domain.of(spec)
    X = np.array([[a, v, z]])
    U = dom.to_unit(X)
    assert np.all((U >= -1e-12) & (U <= 1 + 1e-12))
    np.testing.assert_allclose(dom.from_unit(U), X, rtol=1e-12)


def test_a_list_of_values_is_snapped_to_and_the_sobol_design_repeats_for_its_seed():
    spec = AdaptiveSpec.model_validate({
        "parameters": {"V_rn": [3.0, 12.0], "structure.zeta_c": {"values": [0.01, 0.05]}}, "learn": "A_D",
    })  # fmt: skip
    dom = Domain.of(spec)
    X = dom.from_unit(dom.sobol(64, 3))
    assert set(np.round(X[:, 1], 12)) == {0.01, 0.05}
    assert X[:, 0].min() >= 3.0 and X[:, 0].max() <= 12.0
    np.testing.assert_array_equal(dom.sobol(64, 3), dom.sobol(64, 3))
    assert not np.array_equal(dom.sobol(64, 3), dom.sobol(64, 4))


def test_the_straddle_finds_a_contour_with_fewer_runs_than_a_sobol_design():
    """At 20 runs the level-set rule places the C_lv = 0 contour within 0.03 in A* (RMS), and
    within 0.7 of the best of three scrambled Sobol designs of 20 fitted with the same GP."""
    spec = _spec(goal="contour", level=0.0, budget=20, batch=1)
    dom = Domain.of(spec)
    U, y = _learn(spec, 20)
    adaptive = _contour_error(fit_regressor(U, y, 1), dom)
    sobol = [_contour_error(fit_regressor(S, _clv(dom.from_unit(S)), 1), dom)
             for S in (dom.sobol(20, s) for s in (99, 5, 7))]  # fmt: skip
    assert adaptive < 0.03 and adaptive < 0.7 * min(sobol), (adaptive, sobol)


def test_the_map_rule_lowers_the_error_over_the_domain_and_its_own_estimate_with_it():
    """Integrated variance reduction: from 10 to 30 runs the RMS error over the domain falls
    below 0.05 and below the mean of three Sobol designs of 30 (on a surface this smooth a
    space-filling design is nearly as good: one of the three does better); the model's own
    accuracy estimate (RMS σ) falls with it."""
    spec = _spec(goal="map", budget=30, batch=2)
    dom = Domain.of(spec)
    _, G = dom.grid(25)
    truth = _clv(dom.from_unit(G))

    def rms(gp) -> float:
        return float(np.sqrt(np.mean((gp.predict(G) - truth) ** 2)))

    errs, accs = [], []
    U30, y30 = _learn(spec, 30)  # its first 10 are what a campaign of 10 runs
    for n in (10, 30):
        gp = fit_regressor(U30[:n], y30[:n], 1)
        errs.append(rms(gp))
        accs.append(accuracy(gp, "map", 0.0, G))
    sobol = [rms(fit_regressor(S, _clv(dom.from_unit(S)), 1)) for S in (dom.sobol(30, s) for s in (5, 7, 99))]
    assert errs[1] < 0.05 and errs[1] < 0.4 * errs[0] and errs[1] < np.mean(sobol), (errs, sobol)
    assert accs[1] < 0.75 * accs[0], accs


def test_the_maximum_rule_converges_on_the_peak():
    spec = _spec(goal="maximum", budget=20, batch=1)
    dom = Domain.of(spec)
    U, y = _learn(spec, 20)
    best = dom.from_unit(U[np.argmax(y)][None, :])[0]
    # the peak of _clv is at A* = 0.1 (the domain's edge), V_r = 5.51
    assert abs(best[0] - 0.1) < 0.05 and abs(best[1] - 5.5) < 0.3, best


def test_a_batch_holds_distinct_points_spread_by_the_believer():
    spec = _spec(goal="map", batch=4)
    dom = Domain.of(spec)
    U = dom.sobol(6, 1)
    y = _clv(dom.from_unit(U))
    p = propose(dom, spec, U, y, U, np.zeros(6, bool), 4, 5)
    assert p.points.shape == (4, 2)
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(p.points) for b in p.points[i + 1 :]]
    assert min(gaps) > 0.05, gaps  # the believer's conditioning pushes the picks apart


def test_picks_likely_to_trip_are_refused_and_the_next_best_taken():
    """Runs above A* 0.8 tripped; the classifier's P(trip) there exceeds the 0.3 allowed, so the
    map rule's favourite (the unexplored high-A* corner) is refused and every pick run is below."""
    spec = _spec(goal="map", batch=3, max_trip_probability=0.3)
    dom = Domain.of(spec)
    U_all = dom.sobol(16, 2)
    X = dom.from_unit(U_all)
    failed = X[:, 0] > 0.8
    U, y = U_all[~failed], _clv(X[~failed])
    p = propose(dom, spec, U, y, U_all, failed, 3, 11)
    assert len(p.points) == 3
    assert np.all(dom.from_unit(p.points)[:, 0] < 0.85), dom.from_unit(p.points)
    assert p.refused and all(prob > 0.3 for _, prob in p.refused)
    assert all(dom.from_unit(u[None, :])[0, 0] > 0.7 for u, _ in p.refused)


@pytest.mark.parametrize(
    ("table", "names"),
    [
        ({"parameters": {"amplitude": [0.1, 1.0]}, "learn": "C_lv"}, ["parameters.amplitude", "dotted"]),
        ({"parameters": {"A_star": [1.2, 0.1]}, "learn": "C_lv"}, ["range", "lo < hi"]),
        ({"parameters": {"A_star": [0.1, 1.2]}, "learn": "Clv"}, ["learn", "C_lv"]),
        ({"parameters": {"A_star": {"values": [0.5]}}, "learn": "C_lv"}, ["values", "two or more"]),
        ({"parameters": {"A_star": [0.1, 1.2]}, "learn": "C_lv", "budget": 3, "initial": 5}, ["initial", "budget"]),
        ({"parameters": {"A_star": [0.1, 1.2], "forcing.amplitude": [0.01, 0.02]}, "learn": "C_lv"},
         ["forcing.amplitude", "twice"]),
        ({"parameters": {"A_star": [0.1, 1.2]}, "learn": "C_lv", "goal": "edge"}, ["goal", "contour"]),
    ],
)  # fmt: skip
def test_a_bad_adaptive_table_is_refused_naming_the_key(tmp_path, table, names):
    import json

    from vivrig.campaign.spec import read_campaign
    from vivrig.errors import ConfigError
    from vivrig.shipped import example

    lines = [f'experiment = "{example("vcta/forced-water.toml")}"', "[adaptive]"]
    params = table.pop("parameters")
    lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    lines.append("[adaptive.parameters]")
    for k, v in params.items():
        val = (
            json.dumps(v)
            if isinstance(v, list)
            else "{ " + ", ".join(f"{a} = {json.dumps(b)}" for a, b in v.items()) + " }"
        )
        lines.append(f'"{k}" = {val}')
    f = tmp_path / "c.toml"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError) as err:
        read_campaign(f)
    for n in names:
        assert n in str(err.value), str(err.value)


def test_a_matrix_and_an_adaptive_table_together_are_refused(tmp_path):
    from vivrig.campaign.spec import read_campaign
    from vivrig.errors import ConfigError
    from vivrig.shipped import example

    f = tmp_path / "c.toml"
    f.write_text(
        f'experiment = "{example("vcta/forced-water.toml")}"\n[matrix]\n"forcing.amplitude" = [0.01]\n'
        '[adaptive]\nlearn = "C_lv"\n[adaptive.parameters]\nA_star = [0.1, 1.2]\n'
    )
    with pytest.raises(ConfigError, match=r"either \[matrix\].*or \[adaptive\]"):
        read_campaign(f)
