#!/usr/bin/env python3
"""Writes a random PRISM explicit MDP (.tra) to stdout: STATES states, 2 choices, 5 successors
of probability 0.2 each (seed 1), for docs/benchmarks.md, "Reading explicit models".

usage: random_tra.py STATES > model.tra
"""
import random
import sys

states, choices, successors = int(sys.argv[1]), 2, 5
random.seed(1)
out = sys.stdout
out.write(f"{states} {states * choices} {states * choices * successors}\n")
lines = []
for s in range(states):
    for a in range(choices):
        for t in sorted(random.sample(range(states), successors)):
            lines.append(f"{s} {a} {t} 0.2\n")
    if len(lines) > 100000:
        out.write("".join(lines))
        lines = []
out.write("".join(lines))
