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

"""A node for the launcher tests that fails on its own: ``how:=segv`` or ``how:=exit``."""

import os
import signal
import sys
import time


def main(args=None):
    args = sys.argv if args is None else args
    how = next((a.split(':=', 1)[1] for a in args if a.startswith('how:=')), 'exit')
    print(f'[crashing] up, will {how}', file=sys.stderr, flush=True)
    time.sleep(0.5)
    if how == 'segv':
        os.kill(os.getpid(), signal.SIGSEGV)
    return 3


if __name__ == '__main__':
    sys.exit(main())
