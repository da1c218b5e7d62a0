"""Flights against live autopilots (SITL or real): fly, calibration, the SITL campaign."""
