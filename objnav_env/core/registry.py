"""A tiny typed registry: pluggable parts are chosen by name."""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

from objnav_env.core.validation import did_you_mean

T = TypeVar("T")


class Registry(Generic[T]):
    """Maps names to factories of one kind of part (perception, aggregator, policy, ...).

    Example:
        >>> AGGREGATORS: Registry[Aggregator] = Registry("aggregator")
        >>> @AGGREGATORS.register("latest")
        ... class Latest: ...
        >>> AGGREGATORS.build("latest")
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
