"""The gallery (robustctl.gallery): its scenarios' claims on their quick settings, its registration through the
``robustctl.scenarios`` entry point, the registry's packages, and a rule for every parameter.

The gallery's scenarios are called through ``robustctl.gallery.registry.scenarios()`` here (an environment
installed before the gallery existed has no ``gallery`` entry point); the registry's package handling is
tested with both entry points given explicitly."""
import tomllib
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

from robustctl.gallery.registry import scenarios
from robustctl.gallery.schemas import SCHEMAS
from robustctl.studies import registry

ROOT = Path(__file__).resolve().parents[1]
GALLERY = {sc.name: sc for sc in scenarios()}


@pytest.fixture(scope="module")
def outputs():
    return {}


@pytest.mark.parametrize("name", list(GALLERY))
def test_claims_hold(name, outputs):
    import matplotlib.pyplot as plt
    sc = GALLERY[name]
    out = sc.run(sc.quick)
    for fig in out.figures.values():
        plt.close(fig)
    failed = [f"{c.name}: {c.measured}" for c in out.claims if not c.passed]
    assert not failed, failed
    assert out.claims and all(c.verdict == "pass" for c in out.claims)       # quick n = min_n: all judged
    table = out.tables["laws"]
    assert list(table.columns) == ["law", "settling_time", "chattering", "peak_u", "late_error", "mc_success",
                                   "mc_worst_late_error"]
    assert len(table) == len(sc.resolve()["laws"]) and out.metrics["n_samples"] == sc.quick["n_samples"]
    assert f"seed {0}" in out.notes[0]


def test_the_monte_carlo_follows_its_seed():
    sc = GALLERY["gallery-dc-motor"]
    a, b, c = (sc.run({"n_samples": 50}, seed=s).metrics for s in (0, 0, 1))
    np.testing.assert_equal(a, b)                                # (NaN: the linear law never settles)
    assert a["laws"]["nonsingular_terminal"]["mc_worst_late_error"] != c["laws"]["nonsingular_terminal"]["mc_worst_late_error"]


def test_gallery_is_declared_and_chapter_free():
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert py["project"]["entry-points"]["robustctl.scenarios"]["gallery"] == "robustctl.gallery.registry:scenarios"
    assert "gallery/params/*.toml" in py["tool"]["setuptools"]["package-data"]["robustctl"]
    assert set(GALLERY) == set(SCHEMAS) and len(GALLERY) == 7
    for sc in GALLERY.values():
        assert sc.chapter == 0 and sc.package == "robustctl.gallery" and sc.criteria()
        assert sc.name.startswith("gallery-") and sc.name in (ROOT / "docs" / "catalogue.md").read_text()


def test_every_parameter_has_a_rule():
    import pandas as pd
    from robustctl.studies import schema as rules
    for sc in GALLERY.values():
        flat = pd.json_normalize(sc.defaults(), sep=".").iloc[0].to_dict()          # dotted key -> default
        assert not set(sc.schema.rules) - set(flat), (sc.name, set(sc.schema.rules) - set(flat))
        for key, default in flat.items():
            rule = sc.schema.rules.get(key) or rules.inferred(key, default)
            assert rule is not None and rule.check(key, default, default) is not None, (sc.name, key)


@pytest.mark.parametrize("override, match", [
    ({"laws.sign.reaching": "super-twistin"}, "super-twisting"),
    ({"settle_states": [9]}, "settle_states"),
    ({"settle_tol": [0.01]}, "settle_tol"),
    ({"t_chatter": 10.0}, "t_chatter"),
    ({"spread": 1.0}, "spread"),
    ({"laws.unit_vector_sta.law": "UnitVectorST"}, "UnitVectorSTA"),
])
def test_bad_parameters_name_the_field(override, match):
    with pytest.raises(Exception, match=match):
        GALLERY["gallery-two-link-arm"].resolve(override)


@pytest.fixture
def both_packages(monkeypatch):
    eps = [EntryPoint("gallery", "robustctl.gallery.registry:scenarios", registry.GROUP),
           EntryPoint("ton", "robustctl.ton.registry:scenarios", registry.GROUP)]
    monkeypatch.setattr(registry, "entry_points", lambda group: eps if group == registry.GROUP else [])
    saved = (dict(registry._cache), dict(registry._origin), dict(registry._package))
    for d in (registry._cache, registry._origin, registry._package):
        d.clear()
    yield
    for d, old in zip((registry._cache, registry._origin, registry._package), saved):
        d.clear()
        d.update(old)


def test_registry_keeps_each_scenarios_package(both_packages):
    assert registry.packages() == ["ton", "gallery"]
    assert registry.names("gallery") == list(GALLERY)
    assert len(registry.names("ton")) == 26 and registry.names()[:26] == registry.names("ton")
    assert registry.package_of("gallery-crane") == "gallery" and registry.package_of("rise") == "ton"
    with pytest.raises(Exception, match="gallery"):
        registry.all_scenarios("galery")


def test_list_shows_the_package_and_reproduce_runs_one(both_packages, monkeypatch, capsys, tmp_path):
    from robustctl import cli, output
    cli.main(["list"])
    lines = capsys.readouterr().out.splitlines()
    assert any(line.split()[:2] == ["gallery-pmsm", "gallery"] for line in lines)
    assert any(line.split()[:3] == ["rise", "ton", "ch2"] for line in lines)
    ran = []

    def fake(sc, overrides, seed, out):
        ran.append(sc.name)
        return tmp_path, {"scenario": sc.name, "passed": True, "elapsed_s": 0.0, "claims": []}
    monkeypatch.setattr(output, "run_and_write", fake)
    monkeypatch.setattr(registry, "report_builder", lambda package: None)
    cli.main(["reproduce", "--jobs", "1", "--out", str(tmp_path / "a")])
    assert ran == registry.names("ton")
    ran.clear()
    cli.main(["reproduce", "--jobs", "1", "--package", "gallery", "--quick", "--out", str(tmp_path / "b")])
    assert ran == list(GALLERY)
    assert registry.report_builder("gallery") is None       # the dissertation's report is not the gallery's
