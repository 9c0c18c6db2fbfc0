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
The Cyclone DDS configuration: loopback only unless the user opts in.

By default every participant uses what ROS 2 Jazzy uses under
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: interface ``lo``, multicast disabled,
``localhost`` as the unicast discovery peer, participant index ``auto`` (up to 32
processes per domain and host). A ROS 2 machine set that way sees our topics.

Environment:

``ROS_DOMAIN_ID``
    DDS domain, 0..232 (default 0), as in ROS 2.
``KATANA_SM_DDS_RANGE``
    ``localhost`` (default) or ``subnet``. ``subnet`` is the explicit opt-in to reach
    other machines: Cyclone's own defaults (multicast discovery on the default
    interface), extended by ``CYCLONEDDS_URI`` if set. Under ``localhost``,
    ``CYCLONEDDS_URI`` is ignored so a stray setting cannot open the network.
"""

import contextlib
import os

DOMAIN_ID_ENV = 'ROS_DOMAIN_ID'
RANGE_ENV = 'KATANA_SM_DDS_RANGE'
#: ROS 2 maps participant ports as 7400 + 250 * domain + ...; above 232 they overflow.
MAX_DOMAIN_ID = 232
#: As rmw_cyclonedds on Jazzy: how many participants per host unicast discovery probes.
MAX_AUTO_PARTICIPANT_INDEX = 32

LOCALHOST_XML = (
    '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
    '<General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    '<AllowMulticast>false</AllowMulticast></General>'
    '<Discovery><ParticipantIndex>auto</ParticipantIndex>'
    f'<MaxAutoParticipantIndex>{MAX_AUTO_PARTICIPANT_INDEX}</MaxAutoParticipantIndex>'
    '<Peers><Peer address="localhost"/></Peers></Discovery>'
    '</Domain></CycloneDDS>'
)


class DdsConfigError(ValueError):
    """An environment variable that configures DDS has a bad value; the message names it."""


def domain_id(environ=None):
    """
    Return the DDS domain id from ``ROS_DOMAIN_ID`` (default 0).

    :raises DdsConfigError: if it is not an integer in ``[0, 232]``.
    """
    environ = os.environ if environ is None else environ
    text = environ.get(DOMAIN_ID_ENV, '').strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        raise DdsConfigError(f'{DOMAIN_ID_ENV}={text!r}: expected an integer') from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise DdsConfigError(f'{DOMAIN_ID_ENV}={value}: must be in [0, {MAX_DOMAIN_ID}]')
    return value


def discovery_range(environ=None):
    """
    Return ``'localhost'`` or ``'subnet'`` from ``KATANA_SM_DDS_RANGE``.

    :raises DdsConfigError: for any other value.
    """
    environ = os.environ if environ is None else environ
    value = environ.get(RANGE_ENV, '').strip().lower() or 'localhost'
    if value not in ('localhost', 'subnet'):
        raise DdsConfigError(f"{RANGE_ENV}={value!r}: expected 'localhost' or 'subnet'")
    return value


def config_xml(environ=None):
    """
    Return the Cyclone DDS configuration for this process, or None for Cyclone's defaults.

    :return: the loopback XML under ``localhost``; under ``subnet``, ``CYCLONEDDS_URI``
        (None when unset, i.e. Cyclone's defaults with multicast).
    """
    environ = os.environ if environ is None else environ
    if discovery_range(environ) == 'localhost':
        return LOCALHOST_XML
    return environ.get('CYCLONEDDS_URI') or None


def private_domain_id(offset=0, pid=None):
    """
    Return a domain id of this process's own, for a test run, a benchmark or the demo.

    It is derived from the pid in 100..232, clear of the default 0 and of the small ids
    people pick by hand; distinct ``offset`` values keep different suites of one run
    apart.
    """
    pid = os.getpid() if pid is None else pid
    return 100 + (pid + offset) % (MAX_DOMAIN_ID - 100 + 1)


@contextlib.contextmanager
def loopback_environment(domain):
    """
    Pin ``os.environ`` to ``domain`` on loopback (what child processes inherit), then restore.

    ``KATANA_SM_DDS_RANGE`` is removed and ``CYCLONEDDS_URI`` set to the loopback XML,
    so even a raw Cyclone participant stays on ``lo``.

    :return: a context manager yielding ``domain``.
    """
    keys = (DOMAIN_ID_ENV, RANGE_ENV, 'CYCLONEDDS_URI')
    saved = {key: os.environ.get(key) for key in keys}
    os.environ[DOMAIN_ID_ENV] = str(domain)
    os.environ.pop(RANGE_ENV, None)
    os.environ['CYCLONEDDS_URI'] = LOCALHOST_XML
    try:
        yield domain
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
