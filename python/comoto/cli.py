"""The ``comoto`` command line."""

import argparse
import sys

import numpy as np

from . import __version__
from .errors import ComotoError
from .robot import Robot


def _demo(args):
    """Load a robot and print its tip pose at a configuration."""
    robot = Robot.from_urdf(args.urdf, tip_link=args.tip) if args.urdf else Robot.iiwa14()
    q = np.zeros(robot.dof) if args.q is None else np.array(args.q, dtype=float)
    pose = robot.fk(q, robot.link_names[-1] if args.tip is None else args.tip)
    print(robot)
    print("joints:", ", ".join(robot.joint_names))
    print("q:", np.array2string(q, precision=4))
    with np.printoptions(precision=4, suppress=True):
        print(f"T_base_tip at q:\n{pose}")
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(prog="comoto", description="Anticipatory human-robot collaboration (CoMOTO).")
    parser.add_argument("--version", action="version", version=f"comoto {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    demo = commands.add_parser("demo", help="load a robot (the built-in iiwa by default) and print its tip pose")
    demo.add_argument("--urdf", help="a URDF file instead of the built-in iiwa")
    demo.add_argument("--tip", help="tip link of the chain")
    demo.add_argument("--q", type=float, nargs="+", help="joint values (rad); zeros by default")
    demo.set_defaults(run=_demo)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except ComotoError as error:
        print(f"comoto: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
