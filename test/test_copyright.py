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

"""Every source file carries the Apache-2.0 licence header (as ament_copyright checks)."""

import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKIP_DIRS = {'.venv', '.git', 'build', 'install', 'log', 'results', '__pycache__'}


def python_sources():
    for top, dirs, files in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.endswith('.egg-info')]
        for name in files:
            if name.endswith('.py'):
                yield os.path.join(top, name)


@pytest.mark.linter
@pytest.mark.copyright
def test_copyright():
    try:
        from ament_copyright.main import main
    except ImportError:
        main = None
    if main is not None:
        assert main(argv=['.', 'test']) == 0, 'Found errors'
        return
    missing = []
    for path in python_sources():
        with open(path, encoding='utf-8') as stream:
            head = stream.read(1200)
        if 'Copyright' not in head or 'Licensed under the Apache License, Version 2.0' not in head:
            missing.append(os.path.relpath(path, ROOT))
    assert not missing, 'files without the Apache-2.0 header: ' + ', '.join(missing)
