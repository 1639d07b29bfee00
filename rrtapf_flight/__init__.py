"""rrtapf-flight: RRT + Catmull-Rom + improved APF navigation for Crazyflie swarms.

Data flows one way: mission -> planning -> apf -> controller -> link/runner -> flightlog -> replay.
Imports go one way too, lowest first: errors, params -> mission -> planning -> apf -> metrics ->
controller -> flightlog -> sim -> link -> runner -> replay, papersim -> plots -> rehearsal,
bench -> commands -> cli (the runner writes the log, so the log's package sits below it;
``tests/test_layers.py`` checks every import). The core (params to controller) is pure.
"""

__version__ = "0.1.0"
