"""Writes corridor.json: a small MDP in ilirl's MDP JSON format, an example of bringing your own.

A corridor of 12 cells; actions left, stay, right. Moves succeed with probability 0.9 and
otherwise leave the agent where it is (walls at both ends). Three features per cell, the same
for every action: near the left end (cells 0-1), the middle (cells 2-9), and the right end
(cells 10-11). The expert's reward w* prefers the right end and mildly avoids the middle.
Demonstrations are not in the file: ilirl samples them from the hard-optimal policy of w*, one
from each cell (the start distribution is uniform), 15 steps each.

Run: python3 corridor.py  (needs nothing beyond the standard library)
"""

import json

N = 12
ACTIONS = (-1, 0, 1)  # left, stay, right
SUCCESS = 0.9


def features(s):
    if s <= 1:
        return [1.0, 0.0, 0.0]
    if s >= N - 2:
        return [0.0, 0.0, 1.0]
    return [0.0, 1.0, 0.0]


transitions = []
for s in range(N):
    for a, step in enumerate(ACTIONS):
        target = min(max(s + step, 0), N - 1)
        if target == s:
            transitions.append([s, a, s, 1.0])
        else:
            transitions.append([s, a, target, SUCCESS])
            transitions.append([s, a, s, 1.0 - SUCCESS])

mdp = {
    "n_states": N,
    "n_actions": len(ACTIONS),
    "gamma": 0.9,
    "features": [[features(s) for _ in ACTIONS] for s in range(N)],
    "transitions": transitions,
    "start": [1.0 / N] * N,
    "horizon": 15,
    "true_weights": [0.2, -0.1, 0.7],
}

with open("corridor.json", "w") as f:
    json.dump(mdp, f, indent=1)
    f.write("\n")
