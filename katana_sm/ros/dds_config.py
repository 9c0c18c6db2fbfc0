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
The DDS configuration of our processes: discovery and data on loopback unless the user opts in.

Under ``KATANA_SM_DDS_RANGE=localhost`` (the default) a process gets the shipped Fast DDS
profile (loopback UDP and shared memory), ``SKIP_DEFAULT_XML_FILE=1`` and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, and loses the variables that could open the
network; under ``subnet`` its environment is left as the user set it. ``ROS_DOMAIN_ID``
is 0..232 as in ROS 2. docs/middleware.md says why each setting is there.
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
#: What :func:`private_domain_id` hands out: clear of 0 and of the small ids picked by hand.
PRIVATE_DOMAIN_IDS = range(100, MAX_DOMAIN_ID + 1)
DOMAIN_LOCK_DIR_ENV = 'KATANA_SM_DOMAIN_LOCK_DIR'
FASTDDS_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                               'fastdds_localhost.xml')
FASTDDS_PROFILES_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'  # Fast DDS 2.14's name
_REMOVED_UNDER_LOCALHOST = ('ROS_STATIC_PEERS', 'RMW_FASTRTPS_USE_QOS_FROM_XML',
                            'ROS_LOCALHOST_ONLY', 'CYCLONEDDS_URI')


class DdsConfigError(ValueError):
    """An environment variable that configures DDS has a bad value; the message names it."""


def domain_id(environ=None):
    """Return ``ROS_DOMAIN_ID`` (default 0); DdsConfigError unless an integer in [0, 232]."""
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
    """Return ``'localhost'`` (default) or ``'subnet'`` from ``KATANA_SM_DDS_RANGE``."""
    environ = os.environ if environ is None else environ
    value = environ.get(RANGE_ENV, '').strip().lower() or 'localhost'
    if value not in ('localhost', 'subnet'):
        raise DdsConfigError(f"{RANGE_ENV}={value!r}: expected 'localhost' or 'subnet'")
    return value


def loopback_variables():
    """Return ``{name: value}`` of what keeps our processes on loopback."""
    return {FASTDDS_PROFILES_ENV: FASTDDS_PROFILE,
            'SKIP_DEFAULT_XML_FILE': '1', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}


def _pin_loopback(env):
    if discovery_range(env) == 'localhost':
        for key in _REMOVED_UNDER_LOCALHOST:
            env.pop(key, None)
        env.update(loopback_variables())
    return env


def process_environment(environ=None):
    """Return a copy of ``environ`` for a process we start: loopback unless opted out."""
    return _pin_loopback(dict(os.environ if environ is None else environ))


def apply_to_this_process():
    """Keep this process on loopback as well (before its first participant is made)."""
    _pin_loopback(os.environ)


_reserved = {}  # offset -> (domain id, open lock file)


def domain_lock_dir(environ=None):
    environ = os.environ if environ is None else environ
    return environ.get(DOMAIN_LOCK_DIR_ENV) or os.path.join(tempfile.gettempdir(),
                                                            'katana_sm-domain-ids')


def _try_reserve(directory, domain):
    # The open, locked reservation of ``domain``, or None if taken. Read-only: a lock file
    # another user created stays usable to everyone.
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

    Held for this process's life by an exclusive ``flock`` on ``<id>.lock`` (the kernel
    releases it however the process ends); one id per ``offset`` (docs/testing.md).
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
    """Pin ``os.environ`` to ``domain`` on loopback (children inherit it), then restore."""
    keys = (DOMAIN_ID_ENV, RANGE_ENV, *loopback_variables(), *_REMOVED_UNDER_LOCALHOST)
    saved = {key: os.environ.get(key) for key in keys}
    os.environ[DOMAIN_ID_ENV] = str(domain)
    os.environ.pop(RANGE_ENV, None)
    _pin_loopback(os.environ)
    try:
        yield domain
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
