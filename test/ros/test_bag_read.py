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

"""A SQLite bag whose recorder never closed it (no metadata.yaml) is read file by file."""

import os

from katana_sm.ros.bag_read import open_bag
import pytest

rosbags = pytest.importorskip('rosbags')


def test_a_sqlite_bag_without_its_metadata_keeps_every_committed_message(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    string = store.types['std_msgs/msg/String']
    bag = tmp_path / 'bag'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        a = writer.add_connection('/a', 'std_msgs/msg/String', typestore=store)
        b = writer.add_connection('/b', 'std_msgs/msg/String', typestore=store)
        for i in range(6):
            writer.write(a if i % 2 else b, 100 - i,
                         store.serialize_cdr(string(data=str(i)), 'std_msgs/msg/String'))
    os.remove(bag / 'metadata.yaml')
    with open_bag(bag) as opened:
        stamps = [(topic, stamp) for topic, stamp, _ in opened.messages()]
        assert opened.storage == 'sqlite3'
        assert {name: t.count for name, t in opened.topics.items()} == {'/a': 3, '/b': 3}
        assert opened.topics['/a'].type_hash.startswith('RIHS01_')
        assert any('scanned its storage files' in w for w in opened.warnings)
    assert [s for _, s in stamps] == sorted(s for _, s in stamps) == list(range(95, 101))
