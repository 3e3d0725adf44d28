"""The paper's learning: hierarchical (and mono) DDPG. ``config`` holds every knob,
``nets`` the one architecture both levels use, ``replay`` the memories, ``trainer`` the
loop a researcher reads top to bottom, ``checkpoint`` the file format."""
