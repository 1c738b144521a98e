"""Imported by a sweep pool's fork server (``multiprocessing`` forkserver preload) and nowhere else: it
ties the fork server to the sweep's process (:func:`shipcast.testbench.campaign.lifeline.die_with_parent`), so a
killed sweep leaves no fork server behind."""

from .lifeline import die_with_parent

die_with_parent()
