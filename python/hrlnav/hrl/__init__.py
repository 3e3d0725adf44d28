"""The paper's learning: hierarchical (and mono) DDPG. ``config`` holds every knob,
``nets`` the one architecture both levels use, ``replay`` the memories, ``trainer`` the
loop a researcher reads top to bottom, ``checkpoint`` the file format; ``sb3`` lends
``nets``' laser encoder to Stable-Baselines3 policies (the ``hrlnav[sb3]`` extra)."""
