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

"""The Katana URDF: its kinematics against the closed-form model, limits, masses, files."""

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

from katana_sm.sim import description
import numpy as np
import pytest

H, L1, L3 = 0.2015, 0.190, 0.3028
#: The forearm of each variant (m): 300 6M180 and 400 6M180.
FOREARM = {300: 0.139, 400: 0.191}
L2 = FOREARM[300]
NAMES = ['katana_motor1_pan_joint', 'katana_motor2_lift_joint', 'katana_motor3_lift_joint',
         'katana_motor4_lift_joint']
#: The published limits of the 300 6M180 (the default variant).
LOWER = [-3.025528, -0.135228, -2.221804, -2.033309]
UPPER = [2.891097, 2.168572, 2.054223, 1.876133]
SPEED = [2.208932, 1.190799, 1.190799, 2.208932]
#: The 400 6M180's, which differ in the pan's lower and the shoulder's upper limit.
LOWER_400 = [-3.05] + LOWER[1:]
UPPER_400 = [UPPER[0], 2.20] + UPPER[2:]


def closed_form_tcp(q, tool_length=0.0, forearm=L2):
    """
    The published convention, written out (phi = cumulative elevations).

    The shoulder and the elbow lift the arm for a positive angle, the wrist pitch lowers
    the hand (its published joint frame is turned by pi about x).
    """
    phi2 = q[1]
    phi3 = phi2 + q[2]
    phi4 = phi3 - q[3]
    last = L3 + tool_length
    r = L1 * math.cos(phi2) + forearm * math.cos(phi3) + last * math.cos(phi4)
    z = H + L1 * math.sin(phi2) + forearm * math.sin(phi3) + last * math.sin(phi4)
    return np.array([r * math.cos(q[0]), r * math.sin(q[0]), z])


def _rotation(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def urdf_tcp(text, q):
    """Chain the URDF's joint origins and axes (no simulator) up to the marker link."""
    root = ElementTree.fromstring(text)
    joints = {j.find('child').get('link'): j for j in root.findall('joint')}
    chain = []
    link = description.MARKER_LINK
    while link in joints:
        chain.append(joints[link])
        link = joints[link].find('parent').get('link')
    rotation, position = np.eye(3), np.zeros(3)
    angles = dict(zip(NAMES, q))
    for joint in reversed(chain):
        origin = joint.find('origin')
        assert origin.get('rpy') == '0 0 0'
        position = position + rotation @ np.array([float(v) for v in origin.get('xyz').split()])
        if joint.get('type') == 'revolute':
            axis = [float(v) for v in joint.find('axis').get('xyz').split()]
            rotation = rotation @ _rotation(axis, angles[joint.get('name')])
    return position


@pytest.mark.parametrize('variant', [300, 400])
@pytest.mark.parametrize('tool_length', [0.0, 0.15])
def test_urdf_tcp_matches_the_closed_form_kinematics(tool_length, variant):
    # The URDF writes lengths to 6 significant digits, which hold every length here
    # exactly: the chain agrees with the closed form to rounding.
    rng = np.random.default_rng(3)
    text = description.katana_urdf(tool_length, variant=variant)
    for q in rng.uniform(LOWER, UPPER, (200, 4)):
        expected = closed_form_tcp(q, tool_length, FOREARM[variant])
        assert np.linalg.norm(urdf_tcp(text, q) - expected) < 1e-12


def test_urdf_wrist_pitch_lowers_the_hand_as_the_published_joint_does():
    # Our link frames keep the base's orientation, so the wrist pitch's published frame
    # turn (pi about x) shows as an axis reversed from the shoulder's and the elbow's.
    root = ElementTree.fromstring(description.katana_urdf())
    axes = {j.get('name'): j.find('axis').get('xyz') for j in root.findall('joint')
            if j.get('type') == 'revolute'}
    assert axes == {NAMES[0]: '0 0 1', NAMES[1]: '0 -1 0', NAMES[2]: '0 -1 0',
                    NAMES[3]: '0 1 0'}
    text = description.katana_urdf()
    down = urdf_tcp(text, [0.0, 0.0, 0.0, 0.1])[2] - urdf_tcp(text, [0.0, 0.0, 0.0, 0.0])[2]
    assert down == pytest.approx(-L3 * math.sin(0.1), abs=1e-12)


@pytest.mark.parametrize('variant, lower, upper', [(300, LOWER, UPPER),
                                                   (400, LOWER_400, UPPER_400)])
def test_urdf_joints_have_the_katana_names_limits_and_speeds(variant, lower, upper):
    root = ElementTree.fromstring(description.katana_urdf(variant=variant))
    revolute = [j for j in root.findall('joint') if j.get('type') == 'revolute']
    assert [j.get('name') for j in revolute] == NAMES
    for joint, low, high, speed in zip(revolute, lower, upper, SPEED):
        limit = joint.find('limit')
        assert float(limit.get('lower')) == pytest.approx(low, abs=1e-9)
        assert float(limit.get('upper')) == pytest.approx(high, abs=1e-9)
        assert float(limit.get('velocity')) == pytest.approx(speed, abs=1e-9)
        assert float(limit.get('effort')) > 0


def test_urdf_masses_are_those_of_the_katana():
    root = ElementTree.fromstring(description.katana_urdf())
    mass = {link.get('name'): float(link.find('inertial/mass').get('value'))
            for link in root.findall('link')}
    assert mass['katana_base_link'] == pytest.approx(1.4)
    for name in ('katana_motor1_link', 'katana_motor2_link', 'katana_motor3_link'):
        assert 0.75 <= mass[name] <= 0.8
    assert mass['katana_motor4_link'] == pytest.approx(0.7)
    assert mass[description.MARKER_LINK] < 0.05


def test_hand_parts_stop_short_of_the_marker():
    # Every visual of the wrist link other than the thin stem ends before the
    # marker sphere begins, so the hand cannot hide the marker from the front
    # or the sides.
    root = ElementTree.fromstring(description.katana_urdf())
    wrist = next(link for link in root.findall('link')
                 if link.get('name') == 'katana_motor4_link')
    marker_start = L3 - description.MARKER_RADIUS_M
    for visual in wrist.findall('visual'):
        x = float(visual.find('origin').get('xyz').split()[0])
        box = visual.find('geometry/box')
        cylinder = visual.find('geometry/cylinder')
        if box is not None:
            assert x + float(box.get('size').split()[0]) / 2 < marker_start
        elif float(cylinder.get('radius')) > 0.005:  # the stem is thinner
            assert x + float(cylinder.get('radius')) < marker_start


def test_shipped_urdf_files_are_the_generator_s_output():
    directory = description.shipped_urdf_dir()
    for name, text in description.shipped_files().items():
        with open(os.path.join(directory, name), encoding='utf-8') as stream:
            assert stream.read() == text, f'{name} is stale: python -m katana_sm.sim.description'


def test_sphere_mesh_has_unit_mean_radius():
    lines = description.icosphere_obj().splitlines()
    vertices = np.array([[float(v) for v in line.split()[1:]] for line in lines
                         if line.startswith('v ')])
    faces = np.array([[int(f.split('//')[0]) - 1 for f in line.split()[1:]] for line in lines
                      if line.startswith('f ')])
    assert len(faces) == 1280
    assert description._mean_face_radius(vertices, faces, n=20) == pytest.approx(1.0, abs=2e-4)
    radii = np.linalg.norm(vertices, axis=1)
    assert radii.min() > 1.0 and radii.max() < 1.005


def test_tool_length_out_of_range_is_rejected_by_name():
    with pytest.raises(ValueError, match='tool_length'):
        description.katana_urdf(-0.1)


def test_description_camera_and_geometry_modules_need_neither_pybullet_nor_cv2():
    code = ('import sys\nimport katana_sm.sim.description, katana_sm.sim.camera\n'
            'import katana_sm.vision.geometry\n'
            "print(sorted({'pybullet', 'cv2'} & set(m.split('.')[0] for m in sys.modules)))\n")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == '[]'
