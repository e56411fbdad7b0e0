"""An agent directory on disk: its card, its formats, and loading and exporting it.

* :mod:`agents.files.card_schema`: ``card.json``'s format and fields, and reading it
* :mod:`agents.files.policy_schema`: the card's ``policy`` entry (the SB3 policy as JSON)
* :mod:`agents.files.safe_format`: ``model.safetensors`` + ``obs_normalization.npz``, read
  without running code
* :mod:`agents.files.legacy`: SB3's pickle-based files, read only with ``trust_pickle=True``
* :mod:`agents.files.card`: the card and the learning curve a training run writes
* :mod:`agents.files.load`: ``agents.load(path_or_name)`` -> ``AgentPolicy``
* :mod:`agents.files.export`: ``nh-envs export``, pickle-based files to the safe format
"""
