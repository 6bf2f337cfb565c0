# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Message construction for both rclpy and rosbags.

The nodes build rclpy messages; the replay builds rosbags messages for the same topics. Every
conversion builds through a factory, by type name (``geometry_msgs/msg/PointStamped``) and with
keywords, so one conversion serves both. rosbags' dataclasses have no defaults: its factory
fills every field not given with its zero value, as rclpy does.
"""

from abc import ABC, abstractmethod
import dataclasses
import importlib
from typing import Any, Callable, Dict

import numpy as np

_ZEROS: Dict[str, Callable[[], Any]] = {
    'str': str, 'int': int, 'float': float, 'bool': bool,
}


class MessageFactory(ABC):
    """Builds messages by type name; subclasses say how arrays and bytes are held."""

    @abstractmethod
    def make(self, type_name: str, **fields):
        """Return a message of ``type_name`` with the given fields, the others zero."""

    @abstractmethod
    def byte_array(self, data: bytes):
        """Return ``data`` as the value of a ``uint8[]`` field."""

    @abstractmethod
    def byte(self, value: int):
        """Return ``value`` as the value of a ``byte`` field (diagnostic levels)."""

    @abstractmethod
    def float_array(self, values):
        """Return ``values`` as the value of a ``float64[]`` field."""


class RclpyFactory(MessageFactory):
    """Builds rclpy messages (arrays as lists, bytes as ``bytes``)."""

    def __init__(self):
        """Start with an empty class cache."""
        self._classes: Dict[str, type] = {}

    def message_class(self, type_name: str) -> type:
        """Return the rclpy class of ``pkg/msg/Name``."""
        cls = self._classes.get(type_name)
        if cls is None:
            package, _, name = type_name.split('/')
            cls = getattr(importlib.import_module(f'{package}.msg'), name)
            self._classes[type_name] = cls
        return cls

    def make(self, type_name: str, **fields):
        """Return an rclpy message."""
        return self.message_class(type_name)(**fields)

    def byte_array(self, data: bytes):
        """Return bytes (rclpy copies them into its array)."""
        return bytes(data)

    def byte(self, value: int):
        """Return a one-byte ``bytes``."""
        return bytes([value])

    def float_array(self, values):
        """Return a list of floats."""
        return [float(value) for value in values]


class RosbagsFactory(MessageFactory):
    """
    Builds rosbags messages of a typestore (arrays as numpy, levels as ``int``).

    :param typestore: a rosbags typestore (the Jazzy one for Jazzy bags).
    """

    def __init__(self, typestore):
        """Keep the typestore."""
        self.typestore = typestore
        self._missing: Dict[tuple, tuple] = {}

    def make(self, type_name: str, **fields):
        """Return a rosbags message, missing fields zero."""
        # Per type and set of given fields (a call site), the class and the fields to zero.
        key = (type_name, tuple(fields))
        plan = self._missing.get(key)
        if plan is None:
            cls = self.typestore.types[type_name]
            plan = self._missing[key] = (cls, tuple(
                (item.name, item.type) for item in dataclasses.fields(cls)
                if not str(item.type).startswith('ClassVar') and item.name not in fields))
        cls, missing = plan
        for name, annotation in missing:
            fields[name] = self._zero(annotation)
        return cls(**fields)

    def _zero(self, annotation: str):
        if annotation in _ZEROS:
            return _ZEROS[annotation]()
        if annotation.startswith('list['):
            return []
        if annotation.startswith('np.ndarray'):
            dtype = annotation.rsplit('np.dtype[', 1)[1].split(']')[0]
            return np.zeros(0, dtype=getattr(np, dtype.replace('np.', '')))
        return self.make(annotation.replace('__', '/'))

    def byte_array(self, data: bytes):
        """Return a uint8 numpy array."""
        return np.frombuffer(bytes(data), dtype=np.uint8).copy()

    def byte(self, value: int):
        """Return the int."""
        return int(value)

    def float_array(self, values):
        """Return a float64 numpy array."""
        return np.asarray(values, dtype=np.float64)
