"""The SB3 PPO agent: features extractor, settings, imitation warm start, training, loading."""
