"""A tiny typed registry: pluggable parts are chosen by name."""

from __future__ import annotations

import importlib
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Generic, TypeVar

from objnav_env.core.validation import did_you_mean

T = TypeVar("T")


class Registry(Generic[T]):
    """Maps names to factories of one kind of part (perception, method, policy, ...).

    Example:
        >>> METHODS: Registry[MethodMap] = Registry("method")
        >>> @METHODS.register("latest")
        ... class Latest: ...
        >>> METHODS.build("latest")
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._factories: dict[str, Callable[..., T]] = {}

    def register(self, name: str) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator that registers a factory (usually a class) under ``name``."""

        def decorator(factory: Callable[..., T]) -> Callable[..., T]:
            if name in self._factories and self._factories[name] is not factory:
                raise ValueError(f"{self.kind} {name!r} is already registered")
            self._factories[name] = factory
            return factory

        return decorator

    def get(self, name: str) -> Callable[..., T]:
        """Return the factory registered under ``name``.

        Raises:
            ValueError: for an unknown name; the message lists the known names.
        """
        try:
            return self._factories[name]
        except (KeyError, TypeError):
            hint = did_you_mean(name, self.names())
            raise ValueError(
                f"unknown {self.kind} {name!r}{hint}; known: {', '.join(self.names())}"
            ) from None

    def build(self, name: str, **kwargs: object) -> T:
        """Instantiate the part registered under ``name`` with ``kwargs``."""
        return self.get(name)(**kwargs)

    def names(self) -> tuple[str, ...]:
        """Registered names, sorted."""
        return tuple(sorted(self._factories))

    def __contains__(self, name: object) -> bool:
        return name in self._factories


def import_plugin(name: str) -> ModuleType:
    """Import a module that registers its own parts (a method, perception model, policy, ...),
    so that they can be chosen by name; ``evaluate.py --plugin`` calls this.

    Args:
        name: a module name on ``sys.path`` (``my_package.my_method``) or the path of a
            ``.py`` file (imported once, as a module named after the file).

    Raises:
        ValueError: the module or file does not exist.
    """
    path = Path(name)
    if path.suffix == ".py":
        if not path.is_file():
            raise ValueError(f"plugin file {path} not found")
        module_name = path.stem
        if module_name in sys.modules:
            return sys.modules[module_name]
        spec = importlib.util.spec_from_file_location(module_name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[module_name]
            raise
        return module
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name != name.split(".")[0] and error.name != name:
            raise  # the plugin itself imports something missing: show that
        raise ValueError(f"plugin module {name!r} not found on sys.path ({error})") from None
