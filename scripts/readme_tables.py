"""Print the README's observation and reward tables of a robot, as the code defines them.

The tables come from the one definition of each (``envs.mdp.observations.observation_layout``,
``envs.mdp.rewards.REGISTRY`` through ``envs.reward_table``); the tests check that the README holds what this
prints for JVRC-1.

Usage:
    python scripts/readme_tables.py [--robot h1] [--table observations|privileged|rewards]
"""

from __future__ import annotations

import argparse

import envs
from envs.config import EnvConfig, SimConfig
from envs.mdp.observations import observation_layout
from envs.robot.spec import DEFAULT_ROBOT, RobotSpecError, load_robot

TABLES = ("observations", "privileged", "rewards")


def table(name: str, robot: str = DEFAULT_ROBOT) -> str:
    """One of ``TABLES`` for ``robot``, as markdown."""
    if name == "rewards":
        return envs.reward_table(EnvConfig(sim=SimConfig(robot=robot)))
    tokens = ("privileged",) if name == "privileged" else ("robot", "external")
    return observation_layout(robot).markdown_table(tokens)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="a robot name, folder or robot.yaml")
    parser.add_argument("--table", choices=TABLES, action="append", help="the tables to print (default: all)")
    args = parser.parse_args()
    try:
        load_robot(args.robot)
    except RobotSpecError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    for name in args.table or TABLES:
        print(f"{name}:\n\n{table(name, args.robot)}")


if __name__ == "__main__":
    main()
