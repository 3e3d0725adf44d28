"""CADRL, LSTM-RL and SARL, CrowdNav's value-based baselines (SPEC 7): the rotated joint
state and the 81 actions (``joint_state``), the batched one-step lookahead
(``lookahead``), the networks (``nets``), the policy (``policy``), the config
(``config``) and CrowdNav's training (``trainer``)."""
