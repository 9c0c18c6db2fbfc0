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
Run every benchmark module and print one table.

Each ``benchmarks/bench_*.py`` module has ``run(quick=False)`` returning rows,
dicts with ``benchmark``, ``case``, ``value``, ``unit`` and optionally
``baseline`` (the same quantity for a plain reference measured in the same
run) and ``target`` (a string such as ``'<= 0.2'``).
"""

import argparse
import importlib
import json
import os
import pkgutil
import sys

# As the command line does (katana_sm/cli.py): one OpenBLAS thread per process unless
# set, before any benchmark imports numpy, so that the harness is timed as it runs.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')


def _format(value):
    if value is None:
        return '-'
    if isinstance(value, float):
        return f'{value:.4g}'
    return str(value)


def main(argv=None):
    parser = argparse.ArgumentParser(description='katana_sm benchmarks')
    parser.add_argument('--quick', action='store_true', help='smaller sizes, for a smoke run')
    parser.add_argument('--only', default=None, help='run only bench_<ONLY>')
    parser.add_argument('--json', default=None, help='also write the rows to this file')
    args = parser.parse_args(argv)
    here = os.path.dirname(os.path.abspath(__file__))
    names = sorted(m.name for m in pkgutil.iter_modules([here]) if m.name.startswith('bench_'))
    if args.only:
        names = [n for n in names if n == 'bench_' + args.only]
    rows = []
    for name in names:
        module = importlib.import_module('benchmarks.' + name)
        print(f'running {name} ...', file=sys.stderr, flush=True)
        rows.extend(module.run(quick=args.quick))
    header = ('benchmark', 'case', 'value', 'unit', 'baseline', 'target')
    table = [header] + [tuple(_format(r.get(k)) for k in header) for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(header))]
    lines = ['| ' + ' | '.join(c.ljust(w) for c, w in zip(row, widths)) + ' |' for row in table]
    lines.insert(1, '|' + '|'.join('-' * (w + 2) for w in widths) + '|')
    print('\n'.join(lines))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as stream:
            json.dump(rows, stream, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
