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

"""Image message payloads to arrays and back, for any RGB-D camera's encodings."""

from katana_sm.vision.image import depth_scale, image_array, image_payload
import numpy as np
import pytest


def test_colour_and_depth_survive_a_round_trip():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (4, 5, 3), dtype=np.uint8)
    depth = rng.uniform(0.2, 3.0, (4, 5)).astype(np.float32)
    for array, encoding in ((rgb, 'rgb8'), (rgb, 'bgr8'), (depth, '32FC1'),
                            ((depth * 1000).astype(np.uint16), '16UC1')):
        height, width, step, data = image_payload(array, encoding)
        back, back_encoding = image_array(height, width, encoding, step, data)
        assert back_encoding == encoding and np.array_equal(back, array)


def test_padded_rows_big_endian_depth_and_alpha_are_handled():
    depth_mm = np.array([[1000, 2000, 3000], [4000, 5000, 6000]], dtype='>u2')
    padded = np.zeros((2, 8), dtype=np.uint8)  # 6 bytes of pixels + 2 of padding per row
    padded[:, :6] = depth_mm.view(np.uint8).reshape(2, 6)
    array, _ = image_array(2, 3, '16UC1', 8, padded.tobytes(), is_bigendian=True)
    assert array.tolist() == [[1000, 2000, 3000], [4000, 5000, 6000]]
    assert depth_scale('16UC1') == 0.001 and depth_scale('32FC1') == 1.0
    rgba = np.arange(2 * 2 * 4, dtype=np.uint8).reshape(2, 2, 4)
    colour, encoding = image_array(2, 2, 'bgra8', 8, rgba.tobytes())
    assert encoding == 'bgr8' and np.array_equal(colour, rgba[:, :, :3])


def test_unsupported_or_short_images_are_rejected_by_name():
    with pytest.raises(ValueError, match="unsupported image encoding 'yuv422'"):
        image_array(2, 2, 'yuv422', 4, bytes(8))
    with pytest.raises(ValueError, match='expected 12'):
        image_array(2, 2, 'rgb8', 6, bytes(8))
    with pytest.raises(ValueError, match='step 4 is smaller'):
        image_array(2, 2, 'rgb8', 4, bytes(12))
    with pytest.raises(ValueError, match='depth encoding'):
        depth_scale('rgb8')
