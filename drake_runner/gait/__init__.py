"""Gait timing from speed and the contact schedules of running and walking steps."""
