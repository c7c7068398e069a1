"""armlab: adaptive, delay-compensating and energy-optimal control of robot arms on Drake.

Implements the methods of M. Bagheri, "Adaptive and Delay-Compensating Robot
Controllers" (UC San Diego, 2019) for the 7-DOF Baxter arm.
"""

__version__ = "0.1.0"
