"""What the strategy assumes (`Knowledge`, the scenario's `knowledge` section) against the truth."""

import numpy as np
import pytest

from knifegrip.errors import InputError
from knifegrip.geometry import mass_properties, resolve_knife
from knifegrip.mechanics.contact_forces import ContactForceParams
from knifegrip.phases.pivot_settings import Knowledge
from knifegrip.scenario import Scenario, scenario_from_mapping

TRUTH = ContactForceParams(mass=0.2, mu=1.0, eta=0.005, kappa=0.8)


def test_assuming_the_truth_is_the_truth_itself():
    mass = mass_properties(resolve_knife("chef"))
    params, believed = Knowledge().believed(TRUTH, mass)
    assert params is TRUTH and believed is mass  # the same objects: the default episode is untouched


def test_a_misestimate_changes_only_what_it_names():
    mass = mass_properties(resolve_knife("chef"))
    params, believed = Knowledge(mu=0.7, mass_error=0.1).believed(TRUTH, mass)
    assert (params.mu, params.eta, params.kappa) == (0.7, TRUTH.eta, TRUTH.kappa)
    assert params.mass == TRUTH.mass * 1.1 and believed.mass == mass.mass * 1.1
    np.testing.assert_array_equal(believed.inertia, mass.inertia * 1.1)
    np.testing.assert_array_equal(believed.com, mass.com)  # one density error: the same centre of mass


def test_the_scenario_carries_its_knowledge_to_the_planner_and_keeps_the_world_true():
    s = Scenario.model_validate({"mu": 1.2, "knowledge": {"mu": 0.9, "eta": 0.006, "mass_error": -0.1}})
    assert s.pivot_settings().knowledge == Knowledge(mu=0.9, eta=0.006, mass_error=-0.1)
    assert s.scene_config().contact.mu == 1.2  # the simulation's friction is the scenario's
    assert Scenario().pivot_settings().knowledge == Knowledge()


@pytest.mark.parametrize("section", [{"mu": 0.0}, {"eta": -0.001}, {"mass_error": -0.9}, {"guess": 1.0}])
def test_an_impossible_assumption_is_refused_with_its_key(section):
    with pytest.raises(InputError, match="knowledge"):
        scenario_from_mapping({"knowledge": section})
