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

"""Messages of every supported type, built with the DDS classes, for the wire tests."""

from katana_sm.ros.msg import message_class
import numpy as np


def _m(type_name, **fields):
    return message_class(type_name)(**fields)


def _time(sec, nanosec):
    return _m('builtin_interfaces/msg/Time', sec=sec, nanosec=nanosec)


def _header(frame_id, sec=3, nanosec=999_999_999):
    return _m('std_msgs/msg/Header', stamp=_time(sec, nanosec), frame_id=frame_id)


def image_pixels(height, width, seed=0):
    """Return an RGB image with real structure (a gradient plus seeded noise) as bytes."""
    rng = np.random.default_rng(seed)
    rows = np.linspace(0, 255, height)[:, None, None]
    cols = np.linspace(0, 255, width)[None, :, None]
    base = np.concatenate([rows + 0 * cols, cols + 0 * rows, (rows + cols) / 2], axis=2)
    noisy = base + rng.normal(0.0, 8.0, size=base.shape)
    return np.clip(noisy, 0, 255).astype(np.uint8).tobytes()


def samples(image_size=(480, 640)):
    """Return ``{ros_type: [messages]}``: defaults, empty and non-empty sequences, odd strings."""
    height, width = image_size
    dim = _m('std_msgs/msg/MultiArrayDimension', label='joint', size=6, stride=6)
    point = _m('trajectory_msgs/msg/JointTrajectoryPoint', positions=[0.1, -0.2, 0.3],
               velocities=[], accelerations=[1.5], effort=[],
               time_from_start=_m('builtin_interfaces/msg/Duration', sec=0, nanosec=150_000_000))
    status = _m('diagnostic_msgs/msg/DiagnosticStatus', level=b'\x01', name='dsm',
                message='recruited', hardware_id='katana',
                values=[_m('diagnostic_msgs/msg/KeyValue', key='n_neurons', value='1234'),
                        _m('diagnostic_msgs/msg/KeyValue', key='e', value='')])
    gid = _m('rmw_dds_common/msg/Gid', data=bytes(range(1, 17)))
    node_info = _m('rmw_dds_common/msg/NodeEntitiesInfo', node_namespace='/dsm',
                   node_name='dsm_controller', reader_gid_seq=[gid, gid],
                   writer_gid_seq=[_m('rmw_dds_common/msg/Gid', data=b'\xff' * 16)])
    return {
        'builtin_interfaces/msg/Time': [_time(0, 0), _time(-5, 1), _time(2**31 - 1, 999)],
        'builtin_interfaces/msg/Duration': [_m('builtin_interfaces/msg/Duration', sec=-1,
                                               nanosec=500)],
        'std_msgs/msg/Header': [_header(''), _header('a'), _header('base_link')],
        'std_msgs/msg/String': [_m('std_msgs/msg/String', data=s)
                                for s in ('', 'a', 'ab', 'abc', 'babble', 'héllo wörld')],
        'std_msgs/msg/MultiArrayDimension': [dim],
        'std_msgs/msg/MultiArrayLayout': [
            _m('std_msgs/msg/MultiArrayLayout'),
            _m('std_msgs/msg/MultiArrayLayout', dim=[dim, dim], data_offset=3)],
        'std_msgs/msg/Float64MultiArray': [
            _m('std_msgs/msg/Float64MultiArray'),
            _m('std_msgs/msg/Float64MultiArray', data=[0.25, -1.0, 3.5e-9, 1e300]),
            _m('std_msgs/msg/Float64MultiArray',
               layout=_m('std_msgs/msg/MultiArrayLayout', dim=[dim]), data=[1.0] * 6)],
        'sensor_msgs/msg/JointState': [
            _m('sensor_msgs/msg/JointState'),
            _m('sensor_msgs/msg/JointState', header=_header('k'),
               name=['katana_motor1_pan_joint', 'j2', 'j345'],
               position=[0.1, 0.2, 0.3], velocity=[0.0, -1.0, 2.0], effort=[])],
        'sensor_msgs/msg/Image': [
            _m('sensor_msgs/msg/Image'),
            _m('sensor_msgs/msg/Image', header=_header('camera_optical'), height=height,
               width=width, encoding='rgb8', is_bigendian=0, step=3 * width,
               data=image_pixels(height, width)),
            _m('sensor_msgs/msg/Image', header=_header('c'), height=1, width=3,
               encoding='mono8', step=3, data=b'\x01\x02\x03')],
        'sensor_msgs/msg/RegionOfInterest': [
            _m('sensor_msgs/msg/RegionOfInterest', x_offset=1, y_offset=2, height=3, width=4,
               do_rectify=True)],
        'sensor_msgs/msg/CameraInfo': [
            _m('sensor_msgs/msg/CameraInfo'),
            _m('sensor_msgs/msg/CameraInfo', header=_header('cam'), height=480, width=640,
               distortion_model='plumb_bob', d=[0.1, -0.05, 0.0, 0.0, 0.01],
               k=[525.0, 0.0, 319.5, 0.0, 525.0, 239.5, 0.0, 0.0, 1.0],
               r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
               p=[525.0, 0.0, 319.5, 0.0, 0.0, 525.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0],
               binning_x=1, binning_y=2,
               roi=_m('sensor_msgs/msg/RegionOfInterest', width=7, do_rectify=True))],
        'trajectory_msgs/msg/JointTrajectoryPoint': [
            _m('trajectory_msgs/msg/JointTrajectoryPoint'), point],
        'trajectory_msgs/msg/JointTrajectory': [
            _m('trajectory_msgs/msg/JointTrajectory'),
            _m('trajectory_msgs/msg/JointTrajectory', header=_header('arm'),
               joint_names=['a', 'bb', 'ccc', 'dddd', 'eeeee'], points=[point, point])],
        'geometry_msgs/msg/Point': [_m('geometry_msgs/msg/Point', x=0.1, y=-2.0, z=1e-3)],
        'geometry_msgs/msg/PointStamped': [
            _m('geometry_msgs/msg/PointStamped', header=_header('world'),
               point=_m('geometry_msgs/msg/Point', x=0.3, y=0.0, z=0.45))],
        'diagnostic_msgs/msg/KeyValue': [_m('diagnostic_msgs/msg/KeyValue', key='k', value='vv')],
        'diagnostic_msgs/msg/DiagnosticStatus': [_m('diagnostic_msgs/msg/DiagnosticStatus'),
                                                 status],
        'diagnostic_msgs/msg/DiagnosticArray': [
            _m('diagnostic_msgs/msg/DiagnosticArray'),
            _m('diagnostic_msgs/msg/DiagnosticArray', header=_header('m'),
               status=[status, _m('diagnostic_msgs/msg/DiagnosticStatus', name='x')])],
        'rmw_dds_common/msg/Gid': [_m('rmw_dds_common/msg/Gid'), gid],
        'rmw_dds_common/msg/NodeEntitiesInfo': [_m('rmw_dds_common/msg/NodeEntitiesInfo'),
                                                node_info],
        'rmw_dds_common/msg/ParticipantEntitiesInfo': [
            _m('rmw_dds_common/msg/ParticipantEntitiesInfo'),
            _m('rmw_dds_common/msg/ParticipantEntitiesInfo', gid=gid,
               node_entities_info_seq=[node_info, _m('rmw_dds_common/msg/NodeEntitiesInfo',
                                                     node_namespace='/', node_name='b')])],
    }
