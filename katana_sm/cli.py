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
The ``katana-sm`` command line.

``katana-sm reproduce toy --out DIR [--seed S] [--set key=value ...]``
``katana-sm reproduce katana [--seeds N] --out DIR [--profile NAME] [--set key=value ...]``
``katana-sm launch paper|demo|vision|hardware [NAME:=VALUE ...] [--profile NAME]``
``[--params FILE] [--seed S] [--out DIR] [--record BAG]``
``katana-sm record -o BAG [--storage mcap|sqlite3] [topics ...]``
``katana-sm analyze BAG --out DIR``
``katana-sm ablate [--profile best] [--seeds N] [--task continuous|static|both] --out DIR``
``katana-sm compare DIR [DIR ...] --out DIR``: runs of reproduce katana side by side
``katana-sm sweep katana|toy --grid key=v1,v2 [--zip] --seeds N --out DIR [--profile NAME]``
``[--set key=value ...] [--executor local|dask] [--workers N] [--scheduler tcp://HOST:PORT]``
``katana-sm demo --out DIR``: the main job on the embedded defaults.
"""

import argparse
import importlib
import os
import sys

# The harness makes many small array operations, in processes of its own (its
# workers): OpenBLAS's threads add nothing to them but contention, and spin between
# calls. One per process unless the user sets it; before numpy is first imported.
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

from katana_sm.core.checkpoint import CheckpointError  # noqa: E402
from katana_sm.core.config import ConfigError, parse_assignments  # noqa: E402

#: Seeds of a headline number (``reproduce katana``, ``ablate``): the s.d. over seeds of
#: the continuous task is 80 mm, so fewer cannot tell most differences apart.
HEADLINE_SEEDS = 10


def _reproduce_toy(args):
    from katana_sm.experiments import toy
    if args.profile is not None:
        raise ConfigError('profile', 'profiles are for the Katana experiment; the 1-DOF '
                          'experiment takes --set')
    overrides = parse_assignments(args.set)
    if args.seed is not None:
        overrides['seed'] = args.seed
    report, paths = toy.reproduce(args.out, overrides, progress=not args.quiet)
    return report, paths


def _reproduce_katana(args):
    overrides = parse_assignments(args.set)
    if args.profile is not None and (args.body == 'pybullet' or args.vision == 'camera'):
        raise ConfigError('profile', 'the physics and vision loop takes --set only')
    if args.body == 'pybullet' or args.vision == 'camera':
        # Physics and the camera in the loop: a shorter protocol of its own.
        from katana_sm.experiments import vision_loop
        if args.seed is not None:
            overrides['seed'] = args.seed
        overrides['body'] = args.body or 'kinematic'
        overrides['vision'] = args.vision or 'truth'
        return vision_loop.reproduce(args.out, seeds=args.seeds or 1, overrides=overrides,
                                     progress=not args.quiet)
    try:
        katana = importlib.import_module('katana_sm.experiments.katana')
    except ImportError as err:
        raise SystemExit(f'katana-sm: the Katana experiment is not available: {err}')
    if args.seed is not None:
        overrides['seed'] = args.seed
    if args.body is not None:
        overrides['body'] = args.body
    if args.vision is not None:
        overrides['vision'] = args.vision
    return katana.reproduce(args.out, seeds=args.seeds or HEADLINE_SEEDS, overrides=overrides,
                            progress=not args.quiet, profile=args.profile)


def _print_report(report, paths, out):
    summary_md = os.path.join(out, 'summary.md')
    if os.path.exists(summary_md):
        with open(summary_md, encoding='utf-8') as stream:
            print(stream.read())
    figures = [p for p in paths if str(p).endswith('.png')]
    if figures:
        print('figures:')
        for path in figures:
            print('  ' + str(path))
    print('all outputs in ' + os.path.abspath(out))


def cmd_reproduce(args):
    if args.experiment == 'toy':
        report, paths = _reproduce_toy(args)
    else:
        result = _reproduce_katana(args)
        report, paths = result if isinstance(result, tuple) else (result, [])
    _print_report(report, paths, args.out)
    return 0


def cmd_ablate(args):
    """Run the ablation of a profile on the static task and print its table."""
    from katana_sm.experiments import ablation
    ablation.run(args.out, seeds=args.seeds, profile=args.profile, workers=args.workers,
                 progress=not args.quiet, task=args.task)
    _print_report(None, [], args.out)
    return 0


def cmd_compare(args):
    """Draw runs of ``reproduce katana`` side by side."""
    from katana_sm.experiments import compare
    try:
        files = compare.compare(args.runs, args.out)
    except compare.CompareError as err:
        print(f'katana-sm compare: error: {err}', file=sys.stderr)
        return 2
    _print_report(None, files, args.out)
    return 0


def cmd_demo(args):
    """Run the main job on the embedded defaults."""
    from katana_sm.experiments import demo
    return demo.main(args.out, seed=args.seed, progress=not args.quiet)


def _launch_arguments(pairs):
    """Parse ``['model:=rl', ...]`` (``ros2 launch``'s form) into ``{'model': 'rl'}``."""
    out = {}
    for pair in pairs:
        name, sep, value = pair.partition(':=')
        if not sep or not name:
            raise ConfigError(pair, "expected a launch argument as name:=value, e.g. 'model:=rl'")
        out[name] = value
    return out


def cmd_launch(args):
    """Start a node graph (rclpy processes) until done or Ctrl-C/SIGTERM."""
    from katana_sm import graphs
    from katana_sm.ros.interface import rclpy_missing
    from katana_sm.ros.launcher import run_graph
    if rclpy_missing():
        print(f'katana-sm launch: error: {rclpy_missing()}', file=sys.stderr)
        return 2
    from katana_sm.profiles import profile_path
    profile = (profile_path(args.profile),) if args.profile else ()
    csv_path = os.path.join(args.out, 'metrics.csv')
    specs = graphs.graph(args.graph, params_files=profile + tuple(args.params),
                         csv_path=csv_path, seed=args.seed,
                         arguments=_launch_arguments(args.arguments))
    recorder = any(s.module == 'katana_sm.nodes.metrics_recorder' for s in specs)
    if recorder:
        os.makedirs(args.out, exist_ok=True)
    env = {'ROS_DOMAIN_ID': str(args.domain_id)} if args.domain_id is not None else None
    if args.record:
        from katana_sm.ros import bag
        from katana_sm.ros.bag_read import BagError
        try:
            code, stats = bag.record_graph(specs, args.record, storage=args.storage, env=env)
        except BagError as err:
            print(f'katana-sm launch: error: {err}', file=sys.stderr)
            return 2
        print(f"bag {args.record}: {stats['messages']} messages")
    else:
        code = run_graph(specs, env=env)
    if recorder:
        print('recorder rows in ' + os.path.abspath(csv_path))
    return 0 if code in (0, None) else 1


def cmd_record(args):
    """Record ROS 2 topics (any DDS vendor's) to a rosbag2 bag until Ctrl-C or SIGTERM."""
    from katana_sm.ros import bag
    return bag.run_record(args)


def cmd_analyze(args):
    """Recompute the reaching metrics and figures from a bag."""
    from katana_sm.experiments import analyze
    return analyze.run_analyze(args)


def build_parser():
    from katana_sm.core.strategies import names as strategy_names
    parser = argparse.ArgumentParser(
        prog='katana-sm',
        description=f"Sensorimotor strategies ({', '.join(strategy_names())}) for reaching "
                    'and tool use on a Katana arm (Braud, Pitti & Gaussier 2015).')
    sub = parser.add_subparsers(dest='command', required=True)

    rep = sub.add_parser('reproduce', help="reproduce the paper's experiments")
    rep.add_argument('experiment', choices=('toy', 'katana'))
    rep.add_argument('--out', required=True, help='output directory')
    rep.add_argument('--seed', type=int, default=None, help='base random seed')
    rep.add_argument('--seeds', type=int, default=None,
                     help=f'number of seeds (katana: default {HEADLINE_SEEDS}, the headline '
                          'numbers; the physics and vision loop: 1)')
    rep.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                     help="override a parameter by its dotted name, e.g. 'dsm.vigilance=0.05'")
    rep.add_argument('--profile', default=None, metavar='NAME',
                     help='katana: a parameter profile, config/NAME.yaml or a params file '
                          "(default: the paper's settings)")
    rep.add_argument('--body', default=None, help='katana: kinematic or pybullet')
    rep.add_argument('--vision', default=None, help='katana: truth or camera')
    rep.add_argument('--quiet', action='store_true', help='no progress bar')
    rep.set_defaults(func=cmd_reproduce)

    lau = sub.add_parser('launch', help='start a node graph (rclpy processes, ROS 2 Jazzy)')
    from katana_sm.graphs import GRAPHS
    lau.add_argument('graph', choices=tuple(GRAPHS),
                     help='; '.join(f'{g.name}: {g.summary}' for g in GRAPHS.values()))
    lau.add_argument('arguments', nargs='*', metavar='NAME:=VALUE',
                     help="the graph's launch arguments, as ros2 launch takes them "
                          '(hardware: model:=rl interface:=velocity ...; the others: '
                          'params_file:=FILE mode:=realtime rate_hz:=50 ...)')
    lau.add_argument('--params', action='append', default=[], metavar='FILE',
                     help="ROS 2 parameter file applied after the graph's own")
    lau.add_argument('--profile', default=None, metavar='NAME',
                     help='a parameter profile, config/NAME.yaml or a params file, applied '
                          "after the graph's own files and before --params")
    lau.add_argument('--seed', type=int, default=None)
    lau.add_argument('--out', default='results/graph', help='where the recorder writes')
    lau.add_argument('--domain-id', type=int, default=None,
                     help="ROS_DOMAIN_ID (default: the environment's)")
    lau.add_argument('--record', metavar='BAG', default=None,
                     help='also record every topic of the graph to this rosbag2 bag')
    lau.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                     help='bag storage with --record (default: mcap)')
    lau.set_defaults(func=cmd_launch)

    from katana_sm.experiments.analyze import add_analyze_arguments
    from katana_sm.ros.bag import add_record_arguments
    rec = sub.add_parser('record', help='record ROS 2 topics to a rosbag2 bag (through rclpy)')
    add_record_arguments(rec)
    rec.set_defaults(func=cmd_record)
    ana = sub.add_parser('analyze', help='recompute the reaching metrics and figures from a bag')
    add_analyze_arguments(ana)
    ana.set_defaults(func=cmd_analyze)

    abl = sub.add_parser('ablate', help="what each of a profile's means does, alone and "
                                        'without it (continuous and static tasks)')
    abl.add_argument('--profile', default='best', metavar='NAME')
    abl.add_argument('--seeds', type=int, default=HEADLINE_SEEDS)
    abl.add_argument('--task', choices=('continuous', 'static', 'both'), default='both',
                     help="continuous (the paper's task), static, or both (default)")
    abl.add_argument('--workers', type=int, default=2, help='processes running seeds')
    abl.add_argument('--out', required=True, help='output directory')
    abl.add_argument('--quiet', action='store_true', help='no progress bar')
    abl.set_defaults(func=cmd_ablate)

    com = sub.add_parser('compare', help='runs of `reproduce katana` side by side')
    com.add_argument('runs', nargs='+', metavar='DIR', help='output directories')
    com.add_argument('--out', required=True, help='output directory')
    com.set_defaults(func=cmd_compare)

    from katana_sm.experiments.sweep import add_sweep_arguments
    add_sweep_arguments(sub.add_parser(
        'sweep', help='fronts of error against neurons over a grid of parameters and seeds, '
                      'on local processes or a Dask cluster'))

    demo = sub.add_parser('demo', help='run the main job on the embedded defaults')
    demo.add_argument('--out', default='results', help='output directory')
    demo.add_argument('--seed', type=int, default=0)
    demo.add_argument('--quiet', action='store_true', help='no progress bar')
    demo.set_defaults(func=cmd_demo)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, CheckpointError) as err:
        print(f'katana-sm: error: {err}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
