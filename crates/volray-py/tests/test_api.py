"""The package documents and types everything it offers."""

import inspect
from pathlib import Path

import volray


def public_members():
    for name in volray.__all__:
        obj = getattr(volray, name)
        yield name, obj
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if not member.startswith("_") and (callable(value) or isinstance(value, (property, classmethod))):
                    yield f"{name}.{member}", getattr(obj, member)


def test_everything_public_has_a_docstring():
    missing = [name for name, obj in public_members() if not (inspect.getdoc(obj) or "").strip()]
    assert not missing, missing


def test_the_stubs_name_everything_public_and_ship_with_py_typed():
    package = Path(volray.__file__).parent
    stub = (package / "__init__.pyi").read_text()
    assert (package / "py.typed").exists()
    missing = [name for name, _ in public_members() if name.split(".")[-1] not in stub]
    assert not missing, missing
    for key in volray.SETTINGS:
        assert f"    {key}:" in stub, key


def test_presets_list_volray_slicer_and_paraview_names():
    names = volray.presets()
    assert "grey" in names and "ct-bone" in names
    assert any(n.startswith("slicer:") for n in names)
    assert any(n.startswith("paraview:") for n in names)
