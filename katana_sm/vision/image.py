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

"""
``sensor_msgs/Image`` payloads to numpy arrays and back, without cv_bridge.

Only the encodings an RGB-D camera publishes for the tracker are handled:
colour ``rgb8``, ``bgr8`` (``rgba8``/``bgra8`` lose their alpha), depth
``32FC1`` (metres) and ``16UC1``/``mono16`` (millimetres). Rows may be
padded (``step`` larger than a row's bytes) and multi-byte data may be
big-endian.
"""

import numpy as np

_LAYOUT = {  # encoding: (numpy dtype, channels)
    'rgb8': (np.uint8, 3), 'bgr8': (np.uint8, 3), 'rgba8': (np.uint8, 4),
    'bgra8': (np.uint8, 4), '32FC1': (np.float32, 1), '16UC1': (np.uint16, 1),
    'mono16': (np.uint16, 1),
}
#: Metres per unit of each depth encoding.
DEPTH_SCALE = {'32FC1': 1.0, '16UC1': 0.001, 'mono16': 0.001}


def image_array(height, width, encoding, step, data, is_bigendian=False):
    """
    Return an image message's pixels as an array (a view of ``data`` where possible).

    :param height: rows.
    :param width: columns.
    :param encoding: one of ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``, ``32FC1``,
        ``16UC1``, ``mono16``.
    :param step: bytes per row (>= width times the pixel size).
    :param data: the payload (bytes-like).
    :param is_bigendian: byte order of multi-byte encodings.
    :return: ``(array, encoding)``: (H, W, 3) uint8 with encoding ``rgb8`` or
        ``bgr8`` for colour, (H, W) float32 or uint16 for depth.
    """
    if encoding not in _LAYOUT:
        raise ValueError(f'unsupported image encoding {encoding!r}; expected one of '
                         f'{sorted(_LAYOUT)}')
    dtype, channels = _LAYOUT[encoding]
    dtype = np.dtype(dtype).newbyteorder('>' if is_bigendian else '<')
    row_bytes = width * channels * dtype.itemsize
    if step < row_bytes:
        raise ValueError(f'image step {step} is smaller than a row of {row_bytes} bytes')
    buffer = np.frombuffer(data, dtype=np.uint8)
    if buffer.size < step * height:
        raise ValueError(f'image data has {buffer.size} bytes, expected {step * height}')
    rows = buffer[:step * height].reshape(height, step)[:, :row_bytes]
    array = np.ascontiguousarray(rows).view(dtype).reshape(height, width, channels)
    if not dtype.isnative:
        array = array.astype(dtype.newbyteorder('='))
    if channels == 1:
        return array[:, :, 0], encoding
    if channels == 4:
        return np.ascontiguousarray(array[:, :, :3]), encoding[:3] + '8'
    return array, encoding


def depth_scale(encoding):
    """Return metres per unit of a depth ``encoding`` (``32FC1`` 1, ``16UC1`` 0.001)."""
    if encoding not in DEPTH_SCALE:
        raise ValueError(f'unsupported depth encoding {encoding!r}; expected one of '
                         f'{sorted(DEPTH_SCALE)}')
    return DEPTH_SCALE[encoding]


def image_payload(array, encoding):
    """
    Return ``(height, width, step, data)`` of an array for an image message.

    :param array: (H, W, 3) uint8 for ``rgb8``/``bgr8``, (H, W) float32 for
        ``32FC1``, (H, W) uint16 for ``16UC1``.
    :param encoding: the message's encoding.
    """
    expected = {'rgb8': (np.uint8, 3), 'bgr8': (np.uint8, 3), '32FC1': (np.float32, 2),
                '16UC1': (np.uint16, 2)}
    if encoding not in expected:
        raise ValueError(f'unsupported encoding {encoding!r} for publishing')
    dtype, dims = expected[encoding]
    array = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder('<'))
    if array.ndim != dims or (dims == 3 and array.shape[2] != 3):
        raise ValueError(f'{encoding} needs an array of {dims} dimensions'
                         f'{" with 3 channels" if dims == 3 else ""}, got {array.shape}')
    height, width = array.shape[:2]
    return height, width, array.strides[0], array.tobytes()
