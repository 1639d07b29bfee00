"""rrtapf-flight: RRT + Catmull-Rom + improved APF navigation for Crazyflie swarms.

Data flows one way: mission -> planning -> apf -> controller -> link/runner -> flightlog -> replay.
"""

__version__ = "0.1.0"
