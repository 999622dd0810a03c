#!/usr/bin/env python3
"""Writes a model whose AP-VI solve cannot finish on any machine, for the interrupt tests: every
state is absorbing with its own reward, so nothing mixes and the span of the change shrinks only
as gamma^L per cycle; at gamma = 1 - 1e-9 reaching a bound of 1e-6 takes some 10^9 cycles (hours),
and the rounding allowance stays far below the bound throughout, so the precision limit never
ends it either. usage: endless_model.py OUT.json [STATES]"""
import json
import sys

states = int(sys.argv[2]) if len(sys.argv) > 2 else 3000
doc = {
    "format": "fa-mdp/1", "name": "endless", "discount": 1 - 1e-9, "states": states,
    "factors": [{"values": 2, "persistence": 2}, {"values": 3, "persistence": 3}],
    "transitions": [{"state": s, "action": "*", "next": {str(s): 1.0}, "reward": s / states}
                    for s in range(states)],
}
with open(sys.argv[1], "w") as f:
    json.dump(doc, f)
