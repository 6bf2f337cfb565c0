# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
Topic names: the package's own, and ROS 2's rules for checking and resolving them.

The nodes' topics are relative, so they go under the namespace a node runs in; the replay
resolves a bag's topics the same way (:func:`resolve_topic`).
"""

import re

# The topics of the package's interface (relative names); the sensors' wrench topics are more.
INPUT_TOPICS = ('robot_description', 'joint_states', 'base_pose', 'com_commanded')
OUTPUT_TOPICS = ('contacts', 'contacts/frames', 'com', 'com_target', 'chebyshev/radius',
                 'chebyshev/com_radius', 'region/polygon', 'region/margin',
                 'region/target_margin', 'region/commanded_margin', 'region/markers')
# A ROS 2 topic name: relative, absolute (/) or private (~/); tokens of letters, digits and
# underscores, none starting with a digit (substitutions such as {node} are not taken).
_TOPIC_NAME = re.compile(r'(~/|/)?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*')
_NAMESPACE = re.compile(r'/?([A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*)?/?')


def is_topic_name(name: str) -> bool:
    """Whether ``name`` is a ROS 2 topic name (relative, absolute or private)."""
    return bool(_TOPIC_NAME.fullmatch(name))


def namespace_name(namespace: str) -> str:
    """
    Return a namespace in its full form (``/`` or ``/talos``); ``talos`` and ``/talos/`` too.

    :raises ValueError: not a ROS namespace.
    """
    if not _NAMESPACE.fullmatch(namespace):
        raise ValueError(f'{namespace!r} is not a ROS namespace (letters, digits and '
                         'underscores between slashes)')
    return '/' + namespace.strip('/')


def resolve_topic(name: str, namespace: str = '/', node_name: str = '') -> str:
    """
    Return a topic's full name as ROS 2 resolves it for a node.

    Absolute names stay; relative ones go under the namespace, private ones (``~/``) under
    the node's name in it: ``joint_states`` in ``/talos`` is ``/talos/joint_states``.

    :param name: the topic as configured.
    :param namespace: the node's namespace, full form (see :func:`namespace_name`).
    :param node_name: the node's name, for private names.
    """
    if name.startswith('/'):
        return name
    base = namespace.rstrip('/')
    if name.startswith('~/'):
        return f'{base}/{node_name}/{name[2:]}'
    return f'{base}/{name}'
