"""Closed-loop simulation of the UVMS: water forces, thrusters, the dynamic control layer, the pose sources,
the grasp controller, one grasp trial judged by physics, and the trial runner with its report."""
