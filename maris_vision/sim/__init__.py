"""Closed-loop simulation of the UVMS: thruster allocation now; DCL, disturbances and trials to come."""
