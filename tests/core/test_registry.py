import pytest

from objnav_env.agents import POLICIES
from objnav_env.core.registry import Registry
from objnav_env.mapping.methods import METHODS
from objnav_env.perception import PERCEPTIONS


def test_registry_build_and_errors():
    registry: Registry[object] = Registry("widget")

    @registry.register("a")
    class A:
        def __init__(self, value=1):
            self.value = value

    assert registry.build("a", value=3).value == 3
    assert "a" in registry and registry.names() == ("a",)
    with pytest.raises(ValueError, match=r"unknown widget 'b'; known: a"):
        registry.get("b")
    with pytest.raises(ValueError, match="already registered"):
        registry.register("a")(type("Other", (), {}))


@pytest.mark.parametrize("registry", [PERCEPTIONS, METHODS, POLICIES])
def test_shipped_registries_reject_unknown_names(registry):
    assert registry.names()
    with pytest.raises(ValueError, match="known: "):
        registry.get("no-such-name")
