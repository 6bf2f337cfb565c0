# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The balance_monitor authors
"""
The ``contacts`` topic: the active contact set as one sensor_msgs/PointCloud2.

One point per active contact, little-endian, ``height`` 1, fields (all float64 but the last)::

    x y z                 contact origin, world frame [m]
    qx qy qz qw           orientation, world from contact (z: surface normal into the robot)
    friction              friction coefficient of the pyramid
    half_length half_width  rectangle half sizes [m] (0 0: point contact)
    max_normal_force      normal force ceiling [N]
    contact_index         uint32, index of the contact in the estimator's ``contacts.names``

``header.frame_id`` is the world frame, ``header.stamp`` the joint state's stamp. Readers look
fields up by name, so extra fields are ignored. The stages build and read the cloud serialized
(:func:`contacts_to_cloud`, :func:`read_contacts`); :func:`contacts_from_cloud` reads a message
object, as a subscriber in another program gets it. ``contacts/frames`` (geometry_msgs/PoseArray,
the same contacts' frames for RViz) is built serialized too (:func:`contact_frames`).
"""

from dataclasses import dataclass
import functools
import math
import struct
from typing import Optional, Sequence, Tuple

from balance_monitor.core.contact import Contact, ContactError
from msg_conversions.cdr import CdrReader, CdrWriter
from msg_conversions.common import MessageError, Stamp
import numpy as np

FLOAT_FIELDS = ('x', 'y', 'z', 'qx', 'qy', 'qz', 'qw', 'friction', 'half_length', 'half_width',
                'max_normal_force')
INDEX_FIELD = 'contact_index'
_FLOAT64 = 8
_UINT32 = 6
POINT_DTYPE = np.dtype([(name, '<f8') for name in FLOAT_FIELDS] + [(INDEX_FIELD, '<u4')])
_POINT = struct.Struct(f'<{len(FLOAT_FIELDS)}dI')   # one point, packed as POINT_DTYPE
# The largest point numpy can lay out (a C int) [bytes].
MAX_POINT_STEP = 2**31 - 1


def contact_name(index: int, names: Optional[Sequence[str]] = None) -> str:
    """Return a contact's name from its index (``contact_<index>`` when names are unknown)."""
    if names is not None and 0 <= index < len(names):
        return names[index]
    return f'contact_{index}'


@dataclass(frozen=True)
class ContactsReading:
    """
    A ``contacts`` message.

    :ivar stamp: the joint state's stamp.
    :ivar frame_id: the world frame.
    :ivar contacts: the active contacts, in the estimator's order.
    :ivar indices: each one's index in ``contacts.names``.
    """

    stamp: Stamp
    frame_id: str
    contacts: Tuple[Contact, ...]
    indices: Tuple[int, ...]


def _datatype(name: str) -> int:
    return _UINT32 if name == INDEX_FIELD else _FLOAT64


def _encoded_fields() -> bytes:
    writer = CdrWriter()
    writer.uint32(len(POINT_DTYPE.names))
    for name in POINT_DTYPE.names:
        writer.string(name)
        writer.uint32(POINT_DTYPE.fields[name][1])
        writer.uint8(_datatype(name))
        writer.uint32(1)
    return writer.body()


# The PointField sequence this package writes: the same bytes in every message.
_FIELDS_BLOCK = _encoded_fields()
_FIELDS = tuple((name, POINT_DTYPE.fields[name][1], _datatype(name))
                for name in POINT_DTYPE.names)


def contacts_to_cloud(stamp: Stamp, frame_id: str, contacts: Sequence[Contact],
                      indices: Sequence[int]) -> bytes:
    """Return the serialized PointCloud2 of a contact set (``indices``: each contact_index)."""
    points = b''.join(_POINT.pack(*contact.position_m, *contact.orientation_xyzw,
                                  contact.friction, contact.half_length_m, contact.half_width_m,
                                  contact.max_normal_force_n, index)
                      for contact, index in zip(contacts, indices))
    writer = CdrWriter()
    writer.header(stamp, frame_id)
    writer.uint32(1)   # height
    writer.uint32(len(contacts))
    writer.raw(_FIELDS_BLOCK)
    writer.uint8(False)   # is_bigendian
    writer.uint32(POINT_DTYPE.itemsize)
    writer.uint32(POINT_DTYPE.itemsize * len(contacts))
    writer.uint8_sequence(points)
    writer.uint8(True)   # is_dense
    return writer.getvalue()


@functools.lru_cache(maxsize=16)
def read_contacts(data: bytes, names: Optional[tuple] = None) -> ContactsReading:
    """
    Return a serialized ``contacts`` PointCloud2.

    The same cloud is often read by several stages (solver and region in one process): a
    small cache of decoded clouds, keyed by their bytes, decodes it once.

    :param data: the message's CDR bytes.
    :param names: the estimator's ``contacts.names``, to name the contacts (optional).
    :raises MessageError: not a PointCloud2, missing fields, wrong sizes, NaN/Inf, or an
        invalid contact.
    """
    reader = CdrReader(data, 'contacts')
    stamp, frame_id = reader.header()
    height, width = reader.uint32(), reader.uint32()
    fields = _FIELDS if reader.skip_block(_FIELDS_BLOCK) else tuple(
        _read_field(reader) for _ in range(reader.uint32()))
    bigendian = bool(reader.uint8())
    step, _ = reader.uint32(), reader.uint32()
    points = reader.uint8_sequence()
    reader.uint8()   # is_dense, unused: read so that a message cut short is noticed
    contacts, indices = _decode(fields, bigendian, height * width, step, points, names)
    return ContactsReading(stamp, frame_id, contacts, indices)


def _read_field(reader: CdrReader) -> Tuple[str, int, int]:
    name, offset, datatype, _ = reader.string(), reader.uint32(), reader.uint8(), reader.uint32()
    return name, offset, datatype


def contacts_from_cloud(message, names: Optional[Sequence[str]] = None
                        ) -> Tuple[Tuple[Contact, ...], Tuple[int, ...]]:
    """
    Return the contacts and their indices from a ``contacts`` PointCloud2 message object.

    What a subscriber that takes messages (rclpy or rosbags) reads; the stages read the bytes
    with :func:`read_contacts`.

    :param message: the PointCloud2 (rclpy or rosbags).
    :param names: the estimator's ``contacts.names``, to name the contacts (optional).
    :raises MessageError: missing fields, wrong sizes, NaN/Inf, or an invalid contact.
    """
    fields = tuple((field.name, int(field.offset), int(field.datatype))
                   for field in message.fields)
    return _decode(fields, bool(message.is_bigendian), int(message.width) * int(message.height),
                   int(message.point_step), np.asarray(message.data, dtype=np.uint8).tobytes(),
                   None if names is None else tuple(names))


@functools.lru_cache(maxsize=16)
def _cloud_layout(fields: tuple, bigendian: bool, step: int) -> Tuple[np.dtype, Optional[int]]:
    """
    Check a cloud's fields; return the dtype of one point and where its float block starts.

    The block offset is None unless the float fields lie one after the other in
    ``FLOAT_FIELDS`` order (as this package writes them): then they are read as one strided
    view instead of field by field.
    """
    layout = {name: (offset, datatype) for name, offset, datatype in fields}
    missing = [name for name in POINT_DTYPE.names if name not in layout]
    if missing:
        raise MessageError(f'contacts: missing fields {", ".join(missing)}')
    wrong = [name for name in POINT_DTYPE.names
             if layout[name][1] != _datatype(name)]
    if wrong:
        raise MessageError(f'contacts: fields {", ".join(wrong)} have the wrong datatype')
    if bigendian:
        raise MessageError('contacts: big-endian clouds are not supported')
    if not POINT_DTYPE.itemsize <= step <= MAX_POINT_STEP:
        raise MessageError(f'contacts: point_step {step} is not between the '
                           f'{POINT_DTYPE.itemsize} bytes of the fields and {MAX_POINT_STEP}')
    # numpy does not check this: a field past the point (a wild offset) read outside the data.
    outside = [name for name in POINT_DTYPE.names
               if layout[name][0] + POINT_DTYPE.fields[name][0].itemsize > step]
    if outside:
        raise MessageError(f'contacts: fields {", ".join(outside)} end past point_step {step}')
    dtype = np.dtype({'names': list(POINT_DTYPE.names),
                      'formats': [POINT_DTYPE.fields[name][0] for name in POINT_DTYPE.names],
                      'offsets': [layout[name][0] for name in POINT_DTYPE.names],
                      'itemsize': step})
    offsets = [layout[name][0] for name in FLOAT_FIELDS]
    packed = offsets == list(range(offsets[0], offsets[0] + 8 * len(offsets), 8))
    return dtype, offsets[0] if packed else None


def _decode(fields: tuple, bigendian: bool, count: int, step: int, data: bytes,
            names: Optional[tuple]) -> Tuple[Tuple[Contact, ...], Tuple[int, ...]]:
    dtype, float_offset = _cloud_layout(fields, bigendian, step)
    if len(data) != count * step:
        raise MessageError(f'contacts: {len(data)} data bytes for {count} points of '
                           f'{step} bytes')
    points = np.frombuffer(data, dtype=dtype, count=count)
    if not count:
        values = np.zeros((0, len(FLOAT_FIELDS)))
    elif float_offset is not None:
        values = np.ndarray((count, len(FLOAT_FIELDS)), dtype='<f8', buffer=data,
                            offset=float_offset, strides=(step, 8))
    else:
        values = np.column_stack([points[field] for field in FLOAT_FIELDS])
    indices = tuple(points[INDEX_FIELD].tolist())
    if len(set(indices)) != len(indices):
        raise MessageError(f'contacts: contact_index repeats: {list(indices)}')
    contacts = []
    for index, row in zip(indices, values.tolist()):
        name = contact_name(index, names)
        if not all(map(math.isfinite, row)):
            bad = [field for field, value in zip(FLOAT_FIELDS, row) if not math.isfinite(value)]
            raise MessageError(f'contacts: {name}: NaN or Inf in {", ".join(bad)}')
        try:
            contacts.append(Contact(name=name, position_m=row[0:3], orientation_xyzw=row[3:7],
                                    friction=row[7], half_length_m=row[8],
                                    half_width_m=row[9], max_normal_force_n=row[10]))
        except ContactError as error:
            raise MessageError(f'contacts: {error}') from None
    return tuple(contacts), indices


def contact_frames(stamp: Stamp, frame_id: str, contacts: Sequence[Contact]) -> bytes:
    """Return the serialized geometry_msgs/PoseArray of the contact frames (RViz), same order."""
    writer = CdrWriter()
    writer.header(stamp, frame_id)
    writer.uint32(len(contacts))
    writer.float64s([value for contact in contacts
                     for value in (*contact.position_m, *contact.orientation_xyzw)])
    return writer.getvalue()
