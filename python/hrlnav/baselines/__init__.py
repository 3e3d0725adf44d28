"""Baselines the hierarchy is compared with: ``orca`` (straight at the goal under the
guard) and ``route`` (scripted routes round the centre, and ``hrlnav clone-route``, which
copies one into a high actor)."""
