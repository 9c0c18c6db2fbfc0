# Copyright 2026 The katana_sm authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The sensorimotor space: joint and sensor bounds, step size, and normalisation."""

import dataclasses
import functools
import typing

from katana_sm.core.config import ConfigError
import numpy as np


def _frozen(array):
    array.flags.writeable = False
    return array


@dataclasses.dataclass(frozen=True)
class SensorimotorSpace:
    """
    Bounds of the motor and sensor spaces handed to every model.

    Models work in normalised units: joints to [0, 1]^n by the joint limits and
    sensors to [0, 1]^m by the workspace box. Errors are reported in world units.

    :param joint_low: lower joint limits, world units (rad), length ``n``.
    :param joint_high: upper joint limits, length ``n``.
    :param sensor_low: lower corner of the sensor box, world units (m), length ``m``.
    :param sensor_high: upper corner of the sensor box, length ``m``.
    :param step: joint displacement per step for a command of 1 (rad per step).
    :param joint_names: optional names of the joints, length ``n``.
    """

    joint_low: typing.Tuple[float, ...]
    joint_high: typing.Tuple[float, ...]
    sensor_low: typing.Tuple[float, ...]
    sensor_high: typing.Tuple[float, ...]
    step: float
    joint_names: typing.Tuple[str, ...] = ()

    def __post_init__(self):
        for name in ('joint_low', 'joint_high', 'sensor_low', 'sensor_high'):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        object.__setattr__(self, 'joint_names', tuple(str(v) for v in self.joint_names))
        if len(self.joint_low) != len(self.joint_high) or not self.joint_low:
            raise ConfigError('joint_low', 'joint_low and joint_high must have one equal '
                              'non-zero length')
        if len(self.sensor_low) != len(self.sensor_high) or not self.sensor_low:
            raise ConfigError('sensor_low', 'sensor_low and sensor_high must have one equal '
                              'non-zero length')
        if any(h <= lo for lo, h in zip(self.joint_low, self.joint_high)):
            raise ConfigError('joint_high', 'every upper joint limit must exceed the lower one')
        if any(h <= lo for lo, h in zip(self.sensor_low, self.sensor_high)):
            raise ConfigError('sensor_high', 'every upper sensor bound must exceed the lower one')
        if not (np.isfinite(self.step) and self.step > 0):
            raise ConfigError('step', f'must be a positive number, got {self.step!r}')
        if self.joint_names and len(self.joint_names) != len(self.joint_low):
            raise ConfigError('joint_names', 'needs one name per joint')

    @property
    def n_joints(self):
        return len(self.joint_low)

    @property
    def n_sensors(self):
        return len(self.sensor_low)

    # The arrays below are made once per space (read-only): models ask for them at
    # every step, and building them from the tuples each time showed in profiles.

    @functools.cached_property
    def joint_range(self):
        """Joint range per joint, shape ``(n,)`` (read-only)."""
        return _frozen(np.subtract(self.joint_high, self.joint_low))

    @functools.cached_property
    def sensor_scale(self):
        """World units per normalised sensor unit, shape ``(m,)`` (read-only)."""
        return _frozen(np.subtract(self.sensor_high, self.sensor_low))

    @functools.cached_property
    def step_normalised(self):
        """The step in normalised joint units, shape ``(n,)`` (read-only)."""
        return _frozen(self.step / self.joint_range)

    @functools.cached_property
    def joint_low_array(self):
        """``joint_low`` as an array, shape ``(n,)`` (read-only)."""
        return _frozen(np.array(self.joint_low, dtype=float))

    @functools.cached_property
    def joint_high_array(self):
        """``joint_high`` as an array, shape ``(n,)`` (read-only)."""
        return _frozen(np.array(self.joint_high, dtype=float))

    @functools.cached_property
    def sensor_low_array(self):
        """``sensor_low`` as an array, shape ``(m,)`` (read-only)."""
        return _frozen(np.array(self.sensor_low, dtype=float))

    def normalise_joints(self, theta):
        return (np.asarray(theta, dtype=float) - self.joint_low_array) / self.joint_range

    def denormalise_joints(self, theta_n):
        return np.asarray(theta_n, dtype=float) * self.joint_range + self.joint_low_array

    def normalise_sensors(self, x):
        return (np.asarray(x, dtype=float) - self.sensor_low_array) / self.sensor_scale

    def denormalise_sensors(self, x_n):
        return np.asarray(x_n, dtype=float) * self.sensor_scale + self.sensor_low_array

    def to_arrays(self):
        """Return the space as a dict of arrays (for checkpoints)."""
        return {
            'space/joint_low': np.array(self.joint_low),
            'space/joint_high': np.array(self.joint_high),
            'space/sensor_low': np.array(self.sensor_low),
            'space/sensor_high': np.array(self.sensor_high),
            'space/step': np.array(self.step),
            'space/joint_names': np.array(self.joint_names, dtype=str),
        }

    @classmethod
    def from_arrays(cls, arrays):
        """Rebuild a space from :meth:`to_arrays`'s output."""
        return cls(
            joint_low=tuple(arrays['space/joint_low']),
            joint_high=tuple(arrays['space/joint_high']),
            sensor_low=tuple(arrays['space/sensor_low']),
            sensor_high=tuple(arrays['space/sensor_high']),
            step=float(arrays['space/step']),
            joint_names=tuple(str(v) for v in arrays['space/joint_names']),
        )
