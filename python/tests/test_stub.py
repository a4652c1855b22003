"""The stub python/tyrefit/_native.pyi matches the compiled module (every
function's and method's signature, every class and attribute), by mypy's
stubtest; and every public function and class has a docstring."""

import subprocess
import sys

import tyrefit
from conftest import need


def test_stub_matches_the_module():
    need("mypy")
    p = subprocess.run([sys.executable, "-m", "mypy.stubtest", "--ignore-disjoint-bases", "tyrefit._native"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr


def test_every_public_name_has_a_docstring():
    for name in tyrefit.__all__:
        obj = getattr(tyrefit, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), name
    for cls in [tyrefit.Frf, tyrefit.FitResult, tyrefit.FitCollection, tyrefit.Poles]:
        for attr, value in vars(cls).items():
            if not attr.startswith("_"):
                assert (value.__doc__ or "").strip(), f"{cls.__name__}.{attr}"
