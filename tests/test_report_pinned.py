"""The default chef phase-1 episode is pinned, one pin per platform (benchmarks/pin_report.py):
bit for bit (every time-series field's SHA-256, the metrics) where a pin was made on this very
platform, else the reference pin's verdict and every number within the tolerances of
`knifegrip.tolerances` (no test fails only because the CPU's BLAS kernels differ).

Optimisations and refactors must leave the pins unchanged. After a change that is meant to change
the episode (physics tuning, controller gains, new phases), regenerate every pin, one command per
kernel family (the module docstring of benchmarks/pin_report.py), and say so in the commit.
"""

from knifegrip.provenance import platform_fingerprint
from knifegrip.tolerances import compare_episodes


def test_default_chef_episode_matches_the_pin(pin_report, compiled_chef_episode):
    how, diff = pin_report.check(compiled_chef_episode, platform_fingerprint())
    assert not diff, (f"the default episode does not match the pins {how} (regenerate them with "
                      "benchmarks/pin_report.py --update only if that was intended):\n" + "\n".join(diff))


def test_the_pins_name_their_platform_and_one_is_the_reference(pin_report):
    pins = pin_report.load_pins()
    assert len(pins) >= 2
    for platform_id, pin in pins.items():
        assert pin_report.pin_path(platform_id).is_file()  # the file is named by its platform's id
        assert set(pin) == {"platform", "reference", "episode"}
        assert set(pin["platform"]) == set(platform_fingerprint())
    assert len(list(pin_report.PINS.glob(f"{pin_report.STEM}-*.json"))) == len(pins)  # one pin per platform
    assert sum(pin["reference"] for pin in pins.values()) == 1


def test_every_pin_agrees_with_the_reference_within_the_tolerances(pin_report):
    """After a change of the episode, a pin not regenerated on its platform shows here on any machine
    (where the change is beyond the tolerances)."""
    pins = pin_report.load_pins()
    reference = pin_report.reference_pin(pins)
    for platform_id, pin in pins.items():
        assert not compare_episodes(reference["episode"], pin["episode"]), pin_report.pin_path(platform_id).name
