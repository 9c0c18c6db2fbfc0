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
import errno
import fcntl
import os
import tempfile

DOMAIN_ID_ENV = 'ROS_DOMAIN_ID'
RANGE_ENV = 'KATANA_SM_DDS_RANGE'
#: ROS 2 maps participant ports as 7400 + 250 * domain + ...; above 232 they overflow.
MAX_DOMAIN_ID = 232
#: As rmw_cyclonedds on Jazzy: how many participants per host unicast discovery probes.
MAX_AUTO_PARTICIPANT_INDEX = 32
#: The domain ids :func:`private_domain_id` hands out: clear of the default 0 and of the
#: small ids people pick by hand.
PRIVATE_DOMAIN_IDS = range(100, MAX_DOMAIN_ID + 1)
#: Where the reservations of private domain ids are kept (one lock file per id).
DOMAIN_LOCK_DIR_ENV = 'KATANA_SM_DOMAIN_LOCK_DIR'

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


#: This process's reservations: offset -> (domain id, open lock file).
_reserved = {}


def domain_lock_dir(environ=None):
    """Return the directory of the domain id reservations (``KATANA_SM_DOMAIN_LOCK_DIR``)."""
    environ = os.environ if environ is None else environ
    return environ.get(DOMAIN_LOCK_DIR_ENV) or os.path.join(tempfile.gettempdir(),
                                                            'katana_sm-domain-ids')


def _try_reserve(directory, domain):
    """Return the open, exclusively locked reservation file of ``domain``, or None if taken."""
    # Read-only: a lock file another user created stays usable to everyone.
    fd = os.open(os.path.join(directory, f'{domain}.lock'), os.O_RDONLY | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        os.close(fd)
        if err.errno in (errno.EWOULDBLOCK, errno.EACCES):
            return None
        raise
    return fd


def private_domain_id(offset=0):
    """
    Return a domain id no other run on this machine holds, for a test run, a bench or the demo.

    The id (in :data:`PRIVATE_DOMAIN_IDS`) is reserved for as long as this process lives,
    with an exclusive ``flock`` on ``<id>.lock`` in :func:`domain_lock_dir`: two processes
    can never hold the same id, whatever their pids, and the kernel releases the lock
    when the holder exits, even by SIGKILL, so no reservation outlives its run. The same
    ``offset`` in one process gives the same id; distinct offsets give distinct ids
    (different suites of one pytest session). Child processes get the id through
    ``ROS_DOMAIN_ID`` and need no reservation of their own: the parent outlives them.

    :param offset: which of this process's reservations (also where the search starts,
        so that runs started together try different ids first).
    :raises DdsConfigError: when every private id is held, or the directory is unusable.
    """
    if offset in _reserved:
        return _reserved[offset][0]
    directory = domain_lock_dir()
    try:
        os.makedirs(directory, exist_ok=True)
        if os.stat(directory).st_uid == os.geteuid():
            os.chmod(directory, 0o1777)  # shared by every user's runs, like /tmp
    except OSError as err:
        raise DdsConfigError(f'cannot use {directory} for domain id reservations ({err}); '
                             f'set {DOMAIN_LOCK_DIR_ENV} to a writable directory') from None
    ids = list(PRIVATE_DOMAIN_IDS)
    start = (os.getpid() + offset) % len(ids)
    for domain in ids[start:] + ids[:start]:
        try:
            fd = _try_reserve(directory, domain)
        except OSError as err:
            raise DdsConfigError(f'cannot reserve domain id {domain} in {directory}: '
                                 f'{err}') from None
        if fd is not None:
            _reserved[offset] = (domain, fd)
            return domain
    raise DdsConfigError(f'every private domain id ({ids[0]}-{ids[-1]}) is held by a '
                         f'running process (reservations in {directory})')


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
