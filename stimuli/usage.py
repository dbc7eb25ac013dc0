"""Who uses a stimulus set. The apps above this one say (a study with raters uses its set), so that a set's
stimuli never change under a running study while this app stays unaware of what a study is."""
from collections.abc import Callable

_finders: list[Callable] = []


def register_set_users(find: Callable) -> None:
    """``find(stimulus_set) -> list[str]``: what uses the set, as a researcher would name it."""
    if find not in _finders:
        _finders.append(find)


def set_users(stimulus_set) -> list[str]:
    """Everything that uses ``stimulus_set`` now, as named by the registered finders."""
    return [user for find in _finders for user in find(stimulus_set)]
