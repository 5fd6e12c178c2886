#!/usr/bin/env python
"""Train the PPO search agent: ``python train.py --help`` (the installed ``objnav-train``).

The command lives in :mod:`objnav_env.pipelines.train`; this file keeps the layout's
``python train.py`` working from a checkout.
"""

from objnav_env.pipelines._launch import train as main

if __name__ == "__main__":
    main()
