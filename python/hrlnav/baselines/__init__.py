"""Baselines the hierarchy is compared with: ``orca`` (straight at the goal under the
guard), ``wait_go`` (the scripted floor), ``route`` (scripted routes round the centre,
and ``hrlnav clone-route``, which copies one into a high actor), and the learned ones of
SPEC 7: ``value`` (CADRL, LSTM-RL, SARL) and ``ppo_laser`` (Long et al.), with what
their runs share in ``common``."""
