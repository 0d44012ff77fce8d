"""Backends that implement mazebot.robot.Robot: mock, sim (pymunk) and ev3 (python-ev3dev2)."""
