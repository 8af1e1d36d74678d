"""The public surface: every exported name resolves to the object its module defines."""

import importlib

import pytest

import analysis

PACKAGES = ["analysis", "analysis.method", "analysis.study", "analysis.paper", "analysis.real"]


@pytest.mark.parametrize("package", PACKAGES)
def test_every_exported_name_resolves(package):
    module = importlib.import_module(package)
    assert module.__all__, package
    for name in module.__all__:
        value = getattr(module, name)
        defining = importlib.import_module(module._PUBLIC[name])
        assert value is getattr(defining, name), (package, name)
        assert name in dir(module)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'calibrated'"):
        analysis.calibrated  # noqa: B018


def test_the_names_a_user_needs_are_top_level():
    from analysis import AnalysisError, CalibrationError, StudyError, calibrate, load_study  # noqa: F401

    assert issubclass(StudyError, AnalysisError) and issubclass(CalibrationError, AnalysisError)


@pytest.mark.parametrize("package", PACKAGES)
def test_no_export_shadows_a_submodule(package):
    import pkgutil

    module = importlib.import_module(package)
    submodules = {info.name for info in pkgutil.iter_modules(module.__path__)}
    assert not submodules & set(module.__all__), package
