"""legged_gym-style configuration: nested classes whose attributes are the defaults.

A config is a class tree (`class env: num_envs = 4096`), subclassed to override values.
`BaseConfig()` instantiates every nested class, so an instance can be edited per run without
touching the class defaults, and `class_to_dict` turns it into the plain dict that rsl-rl and
the log folder (`config.json`) take.
"""

import inspect


class BaseConfig:
    def __init__(self):
        _instantiate_members(self)


def _instantiate_members(obj):
    for name in dir(obj):
        if name.startswith("__"):
            continue
        value = getattr(obj, name)
        if inspect.isclass(value):
            member = value()
            setattr(obj, name, member)
            _instantiate_members(member)


def class_to_dict(obj) -> dict:
    """Plain-data view of a config instance (callables and private names dropped)."""
    if not hasattr(obj, "__dict__") and not inspect.isclass(obj):
        return obj
    out = {}
    for name in dir(obj):
        if name.startswith("_") or isinstance(getattr(type(obj), name, None), property):  # derived, not set
            continue
        value = getattr(obj, name)
        if callable(value) and not inspect.isclass(value):
            continue
        if isinstance(value, (list, tuple)):
            out[name] = [class_to_dict(v) for v in value]
        elif hasattr(value, "__dict__") or inspect.isclass(value):
            out[name] = class_to_dict(value)
        else:
            out[name] = value
    return out


def update_from_dict(obj, values: dict):
    """Recursively overwrite config attributes from a dict (e.g. a saved config.json)."""
    for key, value in values.items():
        current = getattr(obj, key, None)
        if isinstance(value, dict) and current is not None and hasattr(current, "__dict__"):
            update_from_dict(current, value)
        else:
            setattr(obj, key, value)
