"""Sampling plans (check 4): Latin hypercube and Sobol' plans have the requested marginals, a grid is the
full factorial, truncation keeps values in range, and --runs takes the first runs of the same plan."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from controller.campaign import campaign_from_dict, case_values, plan_table, run_seed
from controller.campaign.sampling import check_runs
from plant.errors import ParameterError

N = 256
"""Runs of the marginal checks (a power of 2: a Sobol' plan of that size is a (t, m, s)-net)."""
KS_PVALUE = 0.01
"""The Kolmogorov-Smirnov test must not reject a marginal at this level (fixed seeds: no flakiness)."""

BASE = {"runs": N, "seed": 11, "mission": {"cycles": 1}, "controllers": {"MPC": {"kind": "mpc"}}}

UNCERTAIN = {
    "hydrodynamics": {
        "KM": {"distribution": "uniform", "relative": 0.2},            # the preset's -169.4 kg/rad: [-203.28, -135.52]
        "KM0": {"distribution": "normal", "mean": 0.0, "std": 2.0},
        "KL": {"distribution": "normal", "relative": 0.1, "truncate": True},
        "KD0": {"distribution": "lognormal", "sigma": 0.3},            # median: the preset's 6.056 kg/m
    },
    "body": {"pitch_inertia": {"distribution": "uniform", "low": 30.0, "high": 40.0}},
}
FAULTS = {"noise_scale": {"distribution": "lognormal", "median": 1.0, "sigma": 0.5}, "dropout": 0.02}

MARGINALS = {
    "hydrodynamics.KM": stats.uniform(loc=-203.28, scale=67.76),
    "hydrodynamics.KM0": stats.norm(loc=0.0, scale=2.0),
    "hydrodynamics.KL": stats.norm(loc=282.2, scale=28.22),  # truncation at 0 removes ~1e-23 of it
    "hydrodynamics.KD0": stats.lognorm(s=0.3, scale=6.056),
    "body.pitch_inertia": stats.uniform(loc=30.0, scale=10.0),
    "faults.noise_scale": stats.lognorm(s=0.5, scale=1.0),
}


def _spec(sampling: str, **changes):
    data = {**BASE, "sampling": sampling, "uncertain": UNCERTAIN, "faults": FAULTS, **changes}
    return campaign_from_dict(data, "test.toml")


@pytest.mark.parametrize("sampling", ["lhs", "sobol", "random"])
def test_plans_have_the_requested_marginals(sampling):
    table = plan_table(_spec(sampling))
    assert set(table) == {*MARGINALS, "faults.dropout"}
    assert np.all(table["faults.dropout"] == 0.02)  # by construction: a fixed value, copied into every run
    for name, dist in MARGINALS.items():
        values = table[name]
        assert values.shape == (N,)
        assert stats.kstest(values, dist.cdf).pvalue > KS_PVALUE, name


@pytest.mark.parametrize("sampling", ["lhs", "sobol"])
def test_stratified_plans_put_one_point_in_each_of_n_equal_probability_strata(sampling):
    """A Latin hypercube, and a Sobol' net of 2^m points, fill each 1/n probability band of every marginal once."""
    table = plan_table(_spec(sampling))
    for name, dist in MARGINALS.items():
        strata = np.floor(dist.cdf(table[name]) * N).astype(int)
        assert sorted(strata.tolist()) == list(range(N)), name


def test_the_sampled_quantities_are_independent():
    table = plan_table(_spec("lhs"))
    names = list(MARGINALS)
    for a, b in itertools.combinations(names, 2):
        assert abs(stats.spearmanr(table[a], table[b]).statistic) < 0.2, (a, b)


def test_a_truncated_distribution_stays_in_the_valid_range():
    uncertain = {"hydrodynamics": {"KL": {"distribution": "normal", "mean": 10.0, "std": 100.0, "truncate": True}}}
    values = plan_table(_spec("lhs", uncertain=uncertain))["hydrodynamics.KL"]
    assert np.all(values > 0)  # KL lies in (0, inf) kg/m/rad
    reference = stats.truncnorm(a=(0.0 - 10.0) / 100.0, b=math.inf, loc=10.0, scale=100.0)
    assert stats.kstest(values, reference.cdf).pvalue > KS_PVALUE
    without = {"hydrodynamics": {"KL": {"distribution": "normal", "mean": 10.0, "std": 100.0}}}
    with pytest.raises(ParameterError, match=r"'campaign.uncertain.hydrodynamics.KL' normal .* outside the valid "
                                             r"range \(0, inf\) kg/m/rad; .* 'truncate = true'"):
        _spec("lhs", uncertain=without)


def test_a_grid_is_the_full_factorial():
    uncertain = {"hydrodynamics": {"KM": {"distribution": "grid", "relative": [-0.2, 0.0, 0.2]},
                                   "KL": {"distribution": "grid", "values": [250.0, 350.0]}},
                 "elevator": {"KM_delta": {"distribution": "grid", "values": [-30.0, -25.0]}}}
    spec = campaign_from_dict({**BASE, "sampling": "grid", "uncertain": uncertain, "faults": {"dropout": 0.01}}
                              | {"runs": 12}, "grid.toml")
    assert spec.runs == 12
    table = plan_table(spec)
    points = list(zip(table["hydrodynamics.KM"], table["hydrodynamics.KL"], table["elevator.KM_delta"]))
    # relative to the preset's -169.4 kg/rad, in the file's order
    expected = list(itertools.product([-135.52, -169.4, -203.28], [250.0, 350.0], [-30.0, -25.0]))
    np.testing.assert_allclose(points, expected, rtol=1e-12)  # the first quantity varies slowest
    without_runs = {k: v for k, v in BASE.items() if k != "runs"}
    assert campaign_from_dict({**without_runs, "sampling": "grid", "uncertain": uncertain}, "g.toml").runs == 12


@pytest.mark.parametrize("sampling", ["random", "sobol", "lhs"])
def test_fewer_runs_are_the_first_runs_of_the_same_plan(sampling):
    spec = _spec(sampling)
    first = plan_table(spec, 10)
    full = plan_table(spec)
    for name in first:
        # bit-identical by construction: a run's sample is a pure function of (spec, run id)
        assert np.array_equal(first[name], full[name][:10])
    if sampling == "lhs":
        with pytest.raises(ParameterError, match=r"--runs 300 exceeds the campaign's lhs plan of 256 runs"):
            check_runs(spec, 300)
    else:
        more = plan_table(spec, N + 10)
        assert np.array_equal(more["hydrodynamics.KM"][:N], full["hydrodynamics.KM"])


def test_a_run_is_a_pure_function_of_the_campaign_and_its_id():
    spec = _spec("sobol")
    assert case_values(spec, 17) == case_values(_spec("sobol"), 17)
    assert run_seed(spec, 17) == run_seed(_spec("sobol"), 17) != run_seed(spec, 18)
    other = _spec("sobol", seed=12)
    assert case_values(other, 17) != case_values(spec, 17)


def test_every_parameter_of_the_set_is_sampleable_by_name():
    """Any name of plant.params.parameter_specs works, new parameters included, with no code naming them."""
    from plant.params import load_params, parameter_specs

    specs = parameter_specs(load_params("htauv"))
    uncertain: dict = {}
    for s in specs:
        spread = 0.01 * abs(s.value) or 1e-4
        uncertain.setdefault(s.section, {})[s.key] = {"distribution": "uniform", "low": s.value - spread,
                                                      "high": s.value + spread, "truncate": True}
    spec = campaign_from_dict({**BASE, "runs": 4, "sampling": "lhs", "uncertain": uncertain}, "all.toml")
    values = case_values(spec, 3)
    for s in specs:
        assert s.name in values
        assert abs(values[s.name] - s.value) <= 0.01 * abs(s.value) + 1e-4
        assert values[s.name] <= s.high and (values[s.name] > s.low if s.low_open else values[s.name] >= s.low)


def test_the_plant_gets_the_sampled_values_and_the_controller_only_the_known_ones():
    from controller.campaign.task import _plant, build_controller

    uncertain = {"hydrodynamics": {"KM": {"distribution": "uniform", "relative": 0.2}},
                 "body": {"cg_z": {"distribution": "uniform", "low": 0.0135, "high": 0.0165,  # the preset's 0.015 +-10%
                                   "known_to_controller": True}}}
    data = {**BASE, "runs": 4, "sampling": "random", "uncertain": uncertain,
            "controllers": {"NE": {"kind": "no_elevator"}}}
    spec = campaign_from_dict(data, "plant.toml")
    values = case_values(spec, 2)
    ctrl = build_controller(spec, spec.controllers[0], values)
    model = ctrl.model
    _, p = _plant(spec, model, values)
    assert p[model.parameter_index("hydrodynamics.KM")] == values["hydrodynamics.KM"] != -169.4
    assert p[model.parameter_index("body.cg_z")] == values["body.cg_z"]
    assert model.p0[model.parameter_index("hydrodynamics.KM")] == -169.4  # a model error: the plant's only
    assert model.p0[model.parameter_index("body.cg_z")] == values["body.cg_z"]  # known to the controller
